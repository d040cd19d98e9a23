//! The scripts' output files (scripts/outfile.py and scripts/outfile.sh, which every script
//! that writes a table, a figure or a document writes through): a link left at the target or
//! at the old fixed temporary name is never written through, and a failed write leaves the
//! old file whole.

use std::path::{Path, PathBuf};
use std::process::Command;

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("fipm-scripts-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs `code` with scripts/ on Python's path, in `cwd`; (exit code, stderr).
fn python(code: &str, cwd: &Path) -> (i32, String) {
    let scripts = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts");
    let out = Command::new("/usr/bin/python3")
        .arg("-c")
        .arg(format!(
            "import sys; sys.path.insert(0, {:?})\nimport outfile\n{code}",
            scripts.display().to_string()
        ))
        .current_dir(cwd)
        .output()
        .expect("/usr/bin/python3 runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Runs `code` in bash with scripts/outfile.sh sourced, in `cwd`; (exit code, stderr).
fn shell(code: &str, cwd: &Path) -> (i32, String) {
    let lib = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/outfile.sh");
    let out = Command::new("bash")
        .arg("-c")
        .arg(format!(
            "set -euo pipefail; . {:?}; {code}",
            lib.display().to_string()
        ))
        .current_dir(cwd)
        .output()
        .expect("bash runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// The two writers: scripts/outfile.py and scripts/outfile.sh.
#[derive(Debug, Clone, Copy)]
enum Writer {
    Python,
    Shell,
}

impl Writer {
    fn run(self, code: &str, cwd: &Path) -> (i32, String) {
        match self {
            Writer::Python => python(code, cwd),
            Writer::Shell => shell(code, cwd),
        }
    }
}

#[test]
fn an_output_replaces_a_link_and_never_writes_through_one() {
    for (w, code) in [
        (
            Writer::Python,
            "outfile.write_text('out/table.md', 'ours\\n')",
        ),
        (Writer::Shell, "to out/table.md echo ours"),
    ] {
        let d = scratch(&format!("links-{w:?}"));
        let outside = d.join("outside");
        std::fs::create_dir(&outside).unwrap();
        std::fs::write(outside.join("victim"), "theirs").unwrap();
        let out = d.join("out");
        std::fs::create_dir(&out).unwrap();
        // A link at the table's own name, and one at the name the scripts used to write
        // through.
        std::os::unix::fs::symlink(outside.join("victim"), out.join("table.md")).unwrap();
        std::os::unix::fs::symlink(outside.join("planted"), out.join("table.md.partial")).unwrap();
        let (status, err) = w.run(code, &d);
        assert_eq!(status, 0, "{w:?}: {err}");
        assert_eq!(
            std::fs::read_to_string(outside.join("victim")).unwrap(),
            "theirs",
            "{w:?}"
        );
        assert!(!outside.join("planted").exists(), "{w:?}");
        let table = out.join("table.md");
        assert!(
            !table.symlink_metadata().unwrap().file_type().is_symlink(),
            "{w:?}"
        );
        assert_eq!(std::fs::read_to_string(&table).unwrap(), "ours\n", "{w:?}");
        // The planted link is not ours to remove; nothing else was left beside the table.
        let mut names: Vec<String> = std::fs::read_dir(&out)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        assert_eq!(names, ["table.md", "table.md.partial"], "{w:?}");
        std::fs::remove_dir_all(d).unwrap();
    }
}

#[test]
fn a_write_that_fails_leaves_the_old_file_and_no_other() {
    for (w, code) in [
        (
            Writer::Python,
            "def half(f):\n    f.write('new, half')\n    raise RuntimeError('the figure failed')\noutfile.replace('table.md', half)",
        ),
        (
            Writer::Shell,
            "to table.md bash -c 'echo new, half; echo the figure failed >&2; exit 3'",
        ),
    ] {
        let d = scratch(&format!("fails-{w:?}"));
        std::fs::write(d.join("table.md"), "old\n").unwrap();
        let (status, err) = w.run(code, &d);
        assert_ne!(status, 0, "{w:?}");
        assert!(err.contains("the figure failed"), "{w:?}: {err}");
        assert_eq!(
            std::fs::read_to_string(d.join("table.md")).unwrap(),
            "old\n",
            "{w:?}"
        );
        assert_eq!(std::fs::read_dir(&d).unwrap().count(), 1, "{w:?}");
        std::fs::remove_dir_all(d).unwrap();
    }
}
