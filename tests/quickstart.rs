//! README.md's quick start, line by line, as a new user runs it on a fresh clone: each line
//! exits 0, and everything it writes lands under `results/quick/`, which git ignores, so the
//! clone's `git status` stays clean. The lines are read from README.md itself, so a change to
//! the README that breaks one, or that writes outside the ignored folder, fails here. The
//! docs' Python examples (` ```python ` blocks, which read the quick start's outputs with
//! pandas) run after it.
//!
//! The lines run with bash in a scratch folder that looks like the checkout where the lines
//! look: `scripts/` and `studies/` are links to the checkout's, `target/release/` a link to
//! the folder holding the fipm binary this test was built with (and the examples, which
//! scripts/test.sh builds first), and `$FIPM_MODELS` the checkout's models. Three lines are
//! not run, each for a reason given in `classify`, and `cargo build` is the build cargo
//! already did for this test.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

const BIN: &str = env!("CARGO_BIN_EXE_fipm");
const ROOT: &str = env!("CARGO_MANIFEST_DIR");
/// Where the README says the quick start writes.
const QUICK: &str = "results/quick/";
/// What the scratch folder links to the checkout: what the quick start's lines name.
const LINKED: [&str; 2] = ["scripts", "studies"];

/// The command lines of README.md's quick start: the first `sh` block after its heading,
/// without the comment lines, continuation lines joined.
fn quick_start_lines() -> Vec<String> {
    let readme = std::fs::read_to_string(Path::new(ROOT).join("README.md")).unwrap();
    let after = readme
        .split_once("\n## Quick start\n")
        .expect("README.md has no \"## Quick start\" section")
        .1;
    let block = after
        .split_once("```sh\n")
        .and_then(|(_, b)| b.split_once("\n```"))
        .expect("README.md's quick start has no ```sh block")
        .0;
    let mut lines = Vec::new();
    let mut pending = String::new();
    for l in block.lines() {
        let l = l.trim();
        if pending.is_empty() && (l.is_empty() || l.starts_with('#')) {
            continue;
        }
        match l.strip_suffix('\\') {
            Some(head) => pending.push_str(head),
            None => {
                pending.push_str(l);
                lines.push(std::mem::take(&mut pending));
            }
        }
    }
    assert!(pending.is_empty(), "the quick start ends in a continuation");
    assert!(lines.len() >= 5, "too few quick-start lines: {lines:?}");
    lines
}

/// The documents whose ` ```python ` blocks need the Python package (`import fipm`) rather
/// than Debian's python3 alone: `python/tests/test_examples.py` runs them, in the venv
/// `scripts/python.sh` installs.
const PACKAGE_DOCS: [&str; 1] = ["docs/python.md"];

/// The ` ```python ` blocks of README.md and docs/*.md (but [`PACKAGE_DOCS`]), each with the
/// document it is in.
fn python_examples() -> Vec<(String, String)> {
    let mut docs = vec![PathBuf::from("README.md")];
    let mut more: Vec<_> = std::fs::read_dir(Path::new(ROOT).join("docs"))
        .unwrap()
        .map(|e| PathBuf::from("docs").join(e.unwrap().file_name()))
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .filter(|p| !PACKAGE_DOCS.iter().any(|d| p == Path::new(d)))
        .collect();
    more.sort();
    docs.extend(more);
    let mut out = Vec::new();
    for doc in docs {
        let text = std::fs::read_to_string(Path::new(ROOT).join(&doc)).unwrap();
        let mut rest = text.as_str();
        while let Some((_, b)) = rest.split_once("```python\n") {
            let (code, after) = b
                .split_once("\n```")
                .unwrap_or_else(|| panic!("{}: an unclosed python block", doc.display()));
            out.push((doc.display().to_string(), code.to_string()));
            rest = after;
        }
    }
    out
}

/// What the test does with one quick-start line.
#[derive(Debug, PartialEq)]
enum Line {
    /// Not run, for this reason.
    Skip(&'static str),
    /// Shell variable assignments that the later lines use: run before each of them.
    Prelude(String),
    /// Run as it stands (bash, in the scratch folder).
    Run(String),
}

fn classify(line: &str) -> Line {
    match line {
        "scripts/setup.sh" => {
            return Line::Skip(
                "installs Debian packages as root: scripts/test.sh runs it before the tests",
            );
        }
        "scripts/test.sh" => return Line::Skip("the test command: this test is part of it"),
        "scripts/reproduce.sh" => {
            return Line::Skip(
                "the main job (minutes long): it rewrites the tracked tables/ and figures/ by \
                 design, and a fresh clone's run changing none of them is what \
                 scripts/measure.sh measures",
            );
        }
        _ => {}
    }
    // Cargo built fipm for this test: what is left of the line is the assignments.
    if let Some(rest) = line.strip_prefix("cargo build --release && ") {
        let assignments = rest.split("&&").map(str::trim);
        for a in assignments.clone() {
            assert!(
                a.split_once('=')
                    .is_some_and(|(k, _)| !k.is_empty() && !k.contains(' ')),
                "quick start: {line:?}: after the build, expected only VAR=VALUE assignments, got {a:?}"
            );
        }
        return Line::Prelude(assignments.collect::<Vec<_>>().join("\n"));
    }
    // The example as the binary `cargo build --release --examples` made (scripts/test.sh does
    // it before the tests; `cargo run` here would rebuild under the test's lock).
    if let Some(rest) = line.strip_prefix("cargo run --release --example ") {
        let (name, args) = rest.split_once(' ').unwrap_or((rest, ""));
        let args = match args.trim() {
            "" => "",
            a => a.strip_prefix("-- ").unwrap_or_else(|| {
                panic!("quick start: {line:?}: cargo options other than --release")
            }),
        };
        let exe = Path::new(BIN).parent().unwrap().join("examples").join(name);
        assert!(
            exe.exists(),
            "{} is not built: run `cargo build --release --examples` (scripts/test.sh does)",
            exe.display()
        );
        return Line::Run(format!("target/release/examples/{name} {args}"));
    }
    assert!(
        !line.starts_with("cargo "),
        "quick start: {line:?}: a cargo line this test does not know how to run: teach classify()"
    );
    Line::Run(line.to_string())
}

/// The scratch folder, set up as the module's documentation says.
fn scratch() -> PathBuf {
    let d = std::env::temp_dir().join(format!("fipm-quickstart-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(d.join("target")).unwrap();
    for l in LINKED {
        std::os::unix::fs::symlink(Path::new(ROOT).join(l), d.join(l)).unwrap();
    }
    std::os::unix::fs::symlink(Path::new(BIN).parent().unwrap(), d.join("target/release")).unwrap();
    d
}

/// Every file and folder under `dir` that the test did not put there, relative to `dir`,
/// without following links.
fn written(dir: &Path) -> BTreeSet<String> {
    fn walk(root: &Path, dir: &Path, out: &mut BTreeSet<String>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            let rel = p.strip_prefix(root).unwrap().to_str().unwrap().to_string();
            if LINKED.contains(&rel.as_str()) || rel == "target" {
                continue;
            }
            let meta = std::fs::symlink_metadata(&p).unwrap();
            if meta.is_dir() {
                walk(root, &p, out);
                out.insert(format!("{rel}/"));
            } else {
                out.insert(rel);
            }
        }
    }
    let mut out = BTreeSet::new();
    walk(dir, dir, &mut out);
    out
}

/// `git status --porcelain` of the checkout, or `None` when it is not a git work tree
/// (a source archive): then only the folder is checked.
fn git_status() -> Option<String> {
    let o = Command::new("git")
        .args(["status", "--porcelain"])
        .current_dir(ROOT)
        .stdin(Stdio::null())
        .output()
        .ok()?;
    o.status
        .success()
        .then(|| String::from_utf8(o.stdout).unwrap())
}

/// Of `paths` (relative to the checkout), those git does not ignore.
fn not_ignored(paths: &BTreeSet<String>) -> Vec<String> {
    let mut child = Command::new("git")
        .args([
            "check-ignore",
            "--no-index",
            "--verbose",
            "--non-matching",
            "--stdin",
        ])
        .current_dir(ROOT)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    {
        use std::io::Write;
        let mut stdin = child.stdin.take().unwrap();
        for p in paths {
            writeln!(stdin, "{p}").unwrap();
        }
    }
    let o = child.wait_with_output().unwrap();
    // --non-matching prints "::\tPATH" for a path no pattern ignores.
    String::from_utf8(o.stdout)
        .unwrap()
        .lines()
        .filter_map(|l| l.strip_prefix("::\t").map(str::to_string))
        .collect()
}

/// Runs `script` with bash in `cwd`; panics naming `what` unless it exits 0. Its stdout.
fn bash(what: &str, script: &str, cwd: &Path) -> String {
    let o = Command::new("bash")
        .args(["-c", script])
        .current_dir(cwd)
        .env("FIPM_MODELS", Path::new(ROOT).join("models"))
        .stdin(Stdio::null())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        o.status.success(),
        "{what} failed ({}), in {}:\n{}",
        o.status,
        cwd.display(),
        &err[err.len().saturating_sub(3000)..]
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

#[test]
fn every_quick_start_line_runs_and_writes_only_under_the_ignored_folder() {
    let status_before = git_status();
    let dir = scratch();
    let mut prelude = String::from("set -euo pipefail\n");
    let started = Instant::now();
    let mut ran = 0;
    for line in quick_start_lines() {
        match classify(&line) {
            Line::Skip(why) => eprintln!("quickstart: skipped {line:?}: {why}"),
            Line::Prelude(p) => {
                prelude.push_str(&p);
                prelude.push('\n');
            }
            Line::Run(cmd) => {
                let t = Instant::now();
                let out = bash(
                    &format!("the quick start's {line:?}"),
                    &format!("{prelude}{cmd}\n"),
                    &dir,
                );
                // The plot prints what it wrote, one line, not the table it plots.
                if cmd.contains("plot_compare.py") {
                    assert_eq!(out.lines().count(), 1, "{line}: printed {out:?}");
                }
                eprintln!("quickstart: {:6.1} s  {line}", t.elapsed().as_secs_f64());
                ran += 1;
            }
        }
    }
    for (doc, code) in python_examples() {
        let t = Instant::now();
        bash(
            &format!("{doc}'s python example"),
            &format!("/usr/bin/python3 - <<'EOF'\n{code}\nEOF\n"),
            &dir,
        );
        eprintln!(
            "quickstart: {:6.1} s  {doc}'s python example",
            t.elapsed().as_secs_f64()
        );
        ran += 1;
    }
    eprintln!(
        "quickstart: {ran} lines and examples in {:.1} s",
        started.elapsed().as_secs_f64()
    );

    let out = written(&dir);
    assert!(
        out.iter().any(|p| p.starts_with(QUICK)),
        "the quick start wrote nothing under {QUICK}: {out:?}"
    );
    let stray: Vec<_> = out
        .iter()
        .filter(|p| !p.starts_with(QUICK) && !QUICK.starts_with(p.as_str()))
        .collect();
    assert!(
        stray.is_empty(),
        "the quick start wrote outside {QUICK} (README.md says it does not): {stray:?}"
    );
    match status_before {
        Some(before) => {
            let shown = not_ignored(&out);
            assert!(
                shown.is_empty(),
                "git would show these outputs of the quick start in a fresh clone: {shown:?}"
            );
            // Nothing was written into the checkout through the links either.
            assert_eq!(
                git_status().unwrap(),
                before,
                "the checkout's git status changed"
            );
        }
        None => eprintln!("quickstart: {ROOT} is not a git work tree: git's view not checked"),
    }
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn the_lines_not_run_are_the_three_named_and_the_build() {
    let lines = quick_start_lines();
    let skipped: Vec<_> = lines
        .iter()
        .filter(|l| matches!(classify(l), Line::Skip(_)))
        .collect();
    assert_eq!(
        skipped,
        [
            "scripts/setup.sh",
            "scripts/test.sh",
            "scripts/reproduce.sh"
        ]
    );
    assert!(
        lines
            .iter()
            .any(|l| matches!(classify(l), Line::Prelude(p) if p.starts_with("fipm="))),
        "no line sets $fipm: {lines:?}"
    );
}
