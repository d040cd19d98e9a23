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

/// The two writers: scripts/outfile.py and scripts/outfile.sh.
#[derive(Debug, Clone, Copy)]
enum Writer {
    Python,
    Shell,
}

impl Writer {
    /// Runs `code` with this writer's helper loaded, under umask 022, in `cwd`; (exit code,
    /// stderr).
    fn run(self, code: &str, cwd: &Path) -> (i32, String) {
        let scripts = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts");
        let (program, script) = match self {
            Writer::Python => (
                "/usr/bin/python3",
                format!(
                    "import os, sys; os.umask(0o022); sys.path.insert(0, {:?})\nimport outfile\n{code}",
                    scripts.display().to_string()
                ),
            ),
            Writer::Shell => (
                "bash",
                format!(
                    "set -euo pipefail; umask 022; . {:?}; {code}",
                    scripts.join("outfile.sh").display().to_string()
                ),
            ),
        };
        let out = Command::new(program)
            .arg("-c")
            .arg(script)
            .current_dir(cwd)
            .output()
            .unwrap_or_else(|e| panic!("{program} runs: {e}"));
        (
            out.status.code().unwrap_or(-1),
            String::from_utf8_lossy(&out.stderr).into_owned(),
        )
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
        // As readable as any new file (the tests run under umask 022): mkstemp's are 0600.
        use std::os::unix::fs::PermissionsExt;
        assert_eq!(
            std::fs::metadata(&table).unwrap().permissions().mode() & 0o777,
            0o644,
            "{w:?}"
        );
        // A link at the name to a folder: replaced, nothing written into the folder.
        std::fs::remove_file(&table).unwrap();
        std::os::unix::fs::symlink(&outside, &table).unwrap();
        let (status, err) = w.run(code, &d);
        assert_eq!(status, 0, "{w:?}: {err}");
        assert!(
            !table.symlink_metadata().unwrap().file_type().is_symlink(),
            "{w:?}"
        );
        assert_eq!(std::fs::read_to_string(&table).unwrap(), "ours\n", "{w:?}");
        assert_eq!(std::fs::read_dir(&outside).unwrap().count(), 1, "{w:?}");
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

/// Where a script writes a file other than through scripts/outfile.*, and why that one may.
const WRITES_ALLOWED: &[(&str, &str)] = &[
    // The fuzzer builds its cases in a folder of its own (tempfile.mkdtemp).
    ("scripts/fuzz_cli.py", "open(f\"{d}/"),
    // measure.sh's log lives in the clone's mktemp -d folder, removed on exit.
    ("scripts/measure.sh", "> \"$clone/log.txt\""),
];

/// No script writes a file by itself: every table, figure and document goes through
/// scripts/outfile.py (`write_text`, `save_figure`, `replace`) or scripts/outfile.sh (`to`).
/// A plain `open(..., "w")`, `savefig(`, `os.replace(`, shell redirect into a file, `cp` or
/// `mv` is what wrote through a link before; this finds one added again.
#[test]
fn every_script_writes_through_the_helpers() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut found = Vec::new();
    let mut files: Vec<PathBuf> = std::fs::read_dir(root.join("scripts"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .chain(
            std::fs::read_dir(root.join("scripts/slurm"))
                .unwrap()
                .map(|e| e.unwrap().path()),
        )
        .chain([root.join(".ci/run")])
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    for path in files {
        let rel = path
            .strip_prefix(root)
            .unwrap()
            .to_string_lossy()
            .into_owned();
        if rel.starts_with("scripts/outfile.") {
            continue;
        }
        let Ok(text) = std::fs::read_to_string(&path) else {
            continue;
        };
        let python = rel.ends_with(".py");
        for (n, line) in text.lines().enumerate() {
            let code = line.trim_start();
            if code.starts_with('#') {
                continue;
            }
            let writes = if python {
                [
                    "savefig(",
                    "os.replace(",
                    "\"w\")",
                    "\"wb\")",
                    "'w')",
                    "'wb')",
                    ", \"w\"",
                    ", 'w'",
                ]
                .iter()
                .any(|p| code.contains(p))
            } else {
                shell_writes(code)
            };
            let allowed = WRITES_ALLOWED
                .iter()
                .any(|(f, what)| *f == rel && code.contains(what));
            if writes && !allowed {
                found.push(format!("{rel}:{}: {code}", n + 1));
            }
        }
    }
    assert!(
        found.is_empty(),
        "writes past scripts/outfile.*:\n{}",
        found.join("\n")
    );
}

/// A shell line that writes a file: a redirect into anything but /dev/null or a descriptor,
/// or a `cp` / `mv` command.
fn shell_writes(code: &str) -> bool {
    let words: Vec<&str> = code.split_whitespace().collect();
    if words.iter().any(|w| *w == "cp" || *w == "mv") {
        return true;
    }
    let bytes = code.as_bytes();
    let mut quoted = None;
    for (i, &b) in bytes.iter().enumerate() {
        match (quoted, b) {
            (None, b'"' | b'\'') => quoted = Some(b),
            (Some(q), _) if b == q => quoted = None,
            (None, b'>') => {
                let rest = code[i + 1..].trim_start_matches('>').trim_start();
                if !(rest.starts_with('&') || rest.starts_with("/dev/null")) {
                    return true;
                }
            }
            _ => {}
        }
    }
    false
}
