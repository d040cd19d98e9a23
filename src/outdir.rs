//! Output folders: what a command may write, what it may remove, and what it must refuse.
//!
//! A folder a command writes holds a manifest ([`MANIFEST`]) naming what fipm wrote there.
//! The rule that keeps a user's files safe: fipm removes a name only if it wrote that name
//! itself and said so in the manifest *before* creating it. While a command runs, the
//! manifest's first line says it is in progress and each new top-level name the command
//! creates is appended (and flushed) before the file is made ([`register`]); a command
//! stopped by SIGKILL therefore leaves a list that covers everything it wrote and nothing a
//! user added. Nothing is ever removed because it is *not* listed.

use std::collections::BTreeSet;
use std::fs::File;
use std::io::Write;
use std::path::{Component, Path, PathBuf};
use std::sync::Mutex;

use anyhow::{Context, Result};

/// The last extension of a file being written ([`crate::trace::AtomicFile`]).
pub const PARTIAL_SUFFIX: &str = ".partial";

/// Whether `name` is one of fipm's files being written ([`crate::trace::AtomicFile`]):
/// `.NAME.PID-N.partial` exactly (a user's `.notes.partial` is not).
pub fn is_partial(name: &str) -> bool {
    let Some(stem) = name
        .strip_prefix('.')
        .and_then(|n| n.strip_suffix(PARTIAL_SUFFIX))
    else {
        return false;
    };
    let Some((rest, tag)) = stem.rsplit_once('.') else {
        return false;
    };
    let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    !rest.is_empty()
        && tag
            .split_once('-')
            .is_some_and(|(pid, n)| digits(pid) && digits(n))
}

/// Refuses a path with a `..` that steps out of a folder that does not exist: fipm would
/// create that folder only to leave it, and the folder the path names would escape the
/// checks made on what was there before.
pub fn refuse_dangling_parent(path: &Path) -> Result<()> {
    let mut so_far = PathBuf::new();
    for c in path.components() {
        if c == Component::ParentDir && !so_far.as_os_str().is_empty() && !so_far.exists() {
            anyhow::bail!(
                "--out {}: `..` after {}, which does not exist; give the folder's own path",
                path.display(),
                so_far.display()
            );
        }
        so_far.push(c);
    }
    Ok(())
}

/// Writes `text` to `dir/name` whole: beside it first, then renamed into place.
fn write_text(dir: &Path, name: &str, text: &str) -> Result<()> {
    let path = dir.join(name);
    let partial = dir.join(format!(".{name}.{}{PARTIAL_SUFFIX}", std::process::id()));
    std::fs::write(&partial, text)
        .and_then(|()| std::fs::rename(&partial, &path))
        .with_context(|| format!("cannot write {}", path.display()))
}

/// The file that marks an output folder as fipm's and lists what the last command wrote
/// there, one name per line.
pub const MANIFEST: &str = ".fipm-outputs";

/// First line of a [`MANIFEST`] while its command runs; the names it has created follow.
const IN_PROGRESS: &str = "# in progress; wrote:";

/// First line of a stopped command's manifest as fipm 0.x before this rule wrote it: it
/// listed what was there *before*, so it names nothing fipm may remove.
const IN_PROGRESS_OLD: &str = "# in progress; kept from before:";

/// The file a command that writes a folder holds locked for its life ([`lock_dir`]).
pub const LOCK: &str = ".fipm-lock";

/// An exclusive lock on an output folder, held until dropped.
#[derive(Debug)]
pub struct DirLock {
    _file: File,
}

/// Creates `dir` if needed and locks it for this process, or fails at once, naming the
/// folder, if another fipm command holds it.
pub fn lock_dir(dir: &Path) -> Result<DirLock> {
    std::fs::create_dir_all(dir).with_context(|| {
        format!(
            "cannot create output folder {} (check the parent exists and is writable, or pick another --out)",
            dir.display()
        )
    })?;
    let path = dir.join(LOCK);
    let file = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .with_context(|| format!("cannot open the lock file {}", path.display()))?;
    match file.try_lock() {
        Ok(()) => Ok(DirLock { _file: file }),
        Err(std::fs::TryLockError::WouldBlock) => anyhow::bail!(
            "output folder {} is in use by another fipm command (it holds {LOCK}); wait for it to finish, or pick another --out",
            dir.display()
        ),
        Err(std::fs::TryLockError::Error(e)) => {
            Err(e).with_context(|| format!("cannot lock {}", path.display()))
        }
    }
}

/// A folder being written by [`in_out_dir`]: its manifest, open for appending, and the
/// top-level names registered in it so far.
struct Root {
    id: u64,
    dir: PathBuf,
    manifest: File,
    names: BTreeSet<String>,
}

/// The folders being written in this process (nested commands push several).
static ROOTS: Mutex<Vec<Root>> = Mutex::new(Vec::new());

/// `path` with its existing part resolved (symbolic links, `..`), so that two spellings of
/// one place compare equal; the part that does not exist yet is appended as written.
fn resolved(path: &Path) -> PathBuf {
    let absolute = if path.is_absolute() {
        path.to_path_buf()
    } else {
        std::env::current_dir().unwrap_or_default().join(path)
    };
    let mut base = absolute.clone();
    let mut tail = Vec::new();
    loop {
        if let Ok(c) = base.canonicalize() {
            let mut out = c;
            for t in tail.iter().rev() {
                out.push(t);
            }
            return out;
        }
        match (base.file_name(), base.parent()) {
            (Some(name), Some(parent)) => {
                tail.push(name.to_os_string());
                base = parent.to_path_buf();
            }
            // A `..` or `.` whose folder does not exist: refused by refuse_dangling_parent
            // before any use that matters; fold it as written.
            _ => return absolute.components().collect(),
        }
    }
}

/// Records, in the manifest of every folder being written that holds it, that fipm is about
/// to create `path` (a file or a folder): its first component below that folder is appended
/// and flushed before this returns, so that even a SIGKILL right after leaves it listed.
/// Paths outside every such folder are not recorded.
pub fn register(path: &Path) -> Result<()> {
    if ROOTS.lock().unwrap_or_else(|e| e.into_inner()).is_empty() {
        return Ok(());
    }
    // Resolved before the lock: canonicalizing is file-system calls, and a study's threads
    // register their runs' files here at once.
    let path = resolved(path);
    let mut roots = ROOTS.lock().unwrap_or_else(|e| e.into_inner());
    for root in roots.iter_mut() {
        let Ok(rest) = path.strip_prefix(&root.dir) else {
            continue;
        };
        let Some(Component::Normal(first)) = rest.components().next() else {
            continue;
        };
        let name = first.to_string_lossy().into_owned();
        if name == MANIFEST || name == LOCK || is_partial(&name) {
            continue;
        }
        if !root.names.contains(&name) && root.dir.join(&name).exists() {
            // Earlier outputs were cleared before the command began: what is there now is a
            // user's (or another program's), and fipm neither overwrites nor lists it.
            anyhow::bail!(
                "{} exists and fipm did not write it; move it away or pick another --out",
                root.dir.join(&name).display()
            );
        }
        if root.names.insert(name.clone()) {
            root.manifest
                .write_all(format!("{name}\n").as_bytes())
                .and_then(|()| root.manifest.flush())
                .with_context(|| {
                    format!(
                        "cannot record {name} in {} (check the folder is writable and the disk not full)",
                        root.dir.join(MANIFEST).display()
                    )
                })?;
        }
    }
    Ok(())
}

/// Pops the folder pushed by [`in_out_dir`], whatever way it returns (a panic too). By id:
/// folders of other threads (tests) may have been pushed since.
struct Pushed(u64);

impl Pushed {
    fn push(dir: &Path) -> Result<Self> {
        let path = dir.join(MANIFEST);
        let mut manifest = std::fs::OpenOptions::new()
            .create(true)
            .truncate(true)
            .write(true)
            .open(&path)
            .with_context(|| format!("cannot write {}", path.display()))?;
        manifest
            .write_all(format!("{IN_PROGRESS}\n").as_bytes())
            .with_context(|| format!("cannot write {}", path.display()))?;
        static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
        let id = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        ROOTS.lock().unwrap_or_else(|e| e.into_inner()).push(Root {
            id,
            dir: resolved(dir),
            manifest,
            names: BTreeSet::new(),
        });
        Ok(Pushed(id))
    }

    /// Removes it; the names registered while it was pushed.
    fn take(&self) -> BTreeSet<String> {
        let mut roots = ROOTS.lock().unwrap_or_else(|e| e.into_inner());
        match roots.iter().position(|r| r.id == self.0) {
            Some(i) => roots.remove(i).names,
            None => BTreeSet::new(),
        }
    }

    /// The names registered while it was pushed.
    fn pop(self) -> BTreeSet<String> {
        self.take()
    }
}

impl Drop for Pushed {
    fn drop(&mut self) {
        self.take();
    }
}

/// Runs `f`, which writes into `dir`, so that `dir` holds this command's outputs and no
/// file of an earlier fipm command into it, and every file a user put there stays:
/// - a missing or empty `dir` is used as it is;
/// - a `dir` fipm wrote before (it has a [`MANIFEST`]) first loses the names that manifest
///   lists (and fipm's unfinished `.partial` files); nothing else in it is touched;
/// - a `dir` that holds only fipm's unfinished files (a command killed before its manifest)
///   loses them;
/// - any other non-empty `dir` is refused, before anything runs, naming one of its files.
///
/// The folder is locked ([`lock_dir`]) while `f` runs. The manifest says "in progress" and
/// grows by each name `f` creates ([`register`]), so a command stopped half-way leaves a
/// folder the next one clears of exactly what it wrote. Afterwards the manifest lists what
/// `f` wrote. If `f` fails, what it wrote is removed; so is `dir` if fipm created it and it
/// is empty then.
pub fn in_out_dir<T>(dir: &Path, f: impl FnOnce() -> Result<T>) -> Result<T> {
    refuse_dangling_parent(dir)?;
    let existed = dir.exists();
    if existed && !dir.is_dir() {
        anyhow::bail!(
            "--out {} is a file, not a folder; pick a folder",
            dir.display()
        );
    }
    if existed {
        // Before the lock file: a folder that is not fipm's is left exactly as it was.
        refuse_foreign(dir)?;
    }
    let _lock = lock_dir(dir)?;
    if existed {
        let replaced = clear_previous_outputs(dir)?;
        if replaced > 0 {
            eprintln!(
                "fipm: replacing the {replaced} output(s) an earlier fipm command wrote in {}",
                dir.display()
            );
        }
    }
    let pushed = match Pushed::push(dir) {
        Ok(p) => p,
        Err(e) => {
            // Not even the manifest could be written (a full disk): a folder fipm created
            // for this command goes again, so nothing is left but what was there.
            if !existed {
                let _ = std::fs::remove_file(dir.join(MANIFEST));
                let _ = std::fs::remove_file(dir.join(LOCK));
                let _ = std::fs::remove_dir(dir);
            }
            return Err(e);
        }
    };
    let result = f();
    let names = pushed.pop();
    match &result {
        Err(_) => {
            for name in &names {
                let _ = remove_entry(dir, name);
            }
            if !existed {
                let _ = std::fs::remove_file(dir.join(MANIFEST));
                let _ = std::fs::remove_file(dir.join(LOCK));
                // Only if empty: a file a user put there meanwhile keeps its folder.
                let _ = std::fs::remove_dir(dir);
            }
        }
        Ok(_) => {
            let written: Vec<&str> = names
                .iter()
                .map(String::as_str)
                .filter(|n| dir.join(n).exists())
                .collect();
            let mut text = written.join("\n");
            text.push('\n');
            write_text(dir, MANIFEST, &text)?;
        }
    }
    result
}

/// Names in `dir` (none if it does not exist), but the manifest and the lock.
fn entries(dir: &Path) -> Result<Vec<String>> {
    if !dir.exists() {
        return Ok(Vec::new());
    }
    let mut names = Vec::new();
    for e in std::fs::read_dir(dir)
        .with_context(|| format!("cannot list output folder {}", dir.display()))?
    {
        let name = e?.file_name().to_string_lossy().into_owned();
        if name != MANIFEST && name != LOCK {
            names.push(name);
        }
    }
    Ok(names)
}

/// Removes `dir/name`, a file or a folder; a missing one is no error.
fn remove_entry(dir: &Path, name: &str) -> Result<()> {
    let path = dir.join(name);
    let gone = if path.is_dir() && !path.is_symlink() {
        std::fs::remove_dir_all(&path)
    } else {
        std::fs::remove_file(&path)
    };
    match gone {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
            Err(e).with_context(|| format!("cannot remove the previous output {}", path.display()))
        }
        _ => Ok(()),
    }
}

/// Refuses a folder without a [`MANIFEST`] that holds anything but fipm's unfinished files.
fn refuse_foreign(dir: &Path) -> Result<()> {
    if dir.join(MANIFEST).exists() {
        return Ok(());
    }
    // A study's folder has no manifest (a study resumes in it): say what it is.
    if dir.join("study-spec.json").exists() {
        anyhow::bail!(
            "output folder {} is a study's folder (it holds study-spec.json); pick another --out",
            dir.display()
        );
    }
    if let Some(other) = entries(dir)?.iter().find(|e| !is_partial(e)) {
        anyhow::bail!(
            "output folder {} holds files fipm did not write (e.g. {other}); pick an empty or new --out folder",
            dir.display()
        );
    }
    Ok(())
}

/// Clears what an earlier command wrote in `dir`, which [`refuse_foreign`] accepted: the
/// names its manifest lists, and fipm's unfinished files. Nothing unlisted goes. Returns how
/// many listed outputs were there.
fn clear_previous_outputs(dir: &Path) -> Result<usize> {
    let manifest = dir.join(MANIFEST);
    let listed = std::fs::read_to_string(&manifest).unwrap_or_default();
    // Only plain names: a manifest edited to point outside the folder is ignored.
    let plain =
        |name: &&str| !(name.is_empty() || name.contains('/') || *name == ".." || *name == ".");
    let mut lines = listed.lines().peekable();
    let old_format = lines.peek() == Some(&IN_PROGRESS_OLD);
    if lines.peek() == Some(&IN_PROGRESS) || old_format {
        lines.next();
    }
    let mut replaced = 0;
    if !old_format {
        for name in lines.filter(plain).filter(|n| !n.starts_with('#')) {
            if name != MANIFEST && name != LOCK && dir.join(name).exists() {
                remove_entry(dir, name)?;
                replaced += 1;
            }
        }
    }
    for e in entries(dir)?.iter().filter(|e| is_partial(e)) {
        if dir.join(e).is_file() {
            remove_entry(dir, e)?;
        }
    }
    match std::fs::remove_file(&manifest) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
            Err(e).with_context(|| format!("cannot remove {}", manifest.display()))
        }
        _ => Ok(replaced),
    }
}

/// Refuses an output path that is one of `inputs` (folders a command reads), holds one, or
/// lies inside one: writing it would first clear files the command is about to read, or put
/// its outputs among a run's own. Checked before anything is touched.
pub fn refuse_out_over_inputs(out: &Path, inputs: &[&Path]) -> Result<()> {
    refuse_dangling_parent(out)?;
    let o = resolved(out);
    for input in inputs {
        let i = resolved(input);
        let relation = if o == i {
            "is"
        } else if i.starts_with(&o) {
            "holds"
        } else if o.starts_with(&i) {
            "lies inside"
        } else {
            continue;
        };
        anyhow::bail!(
            "--out {} {relation} the input {}: writing it would clear or mix with the files this command reads; pick an --out outside every input folder",
            out.display(),
            input.display()
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    // Through the files' own writer, which lists each name as a command writes it.
    use crate::trace::write_text;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("fipm-outdir-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn listed(dir: &Path) -> String {
        std::fs::read_to_string(dir.join(MANIFEST)).unwrap()
    }

    #[test]
    fn a_stopped_command_lists_what_it_wrote_and_the_next_removes_only_that() {
        let dir = scratch("stopped").join("out");
        // A command that writes one file and a folder, then "dies": its manifest stays in
        // progress (simulated by failing after writing, then restoring what it had listed).
        in_out_dir(&dir, || {
            write_text(&dir, "a.csv", "1\n")?;
            register(&dir.join("runs"))?;
            std::fs::create_dir_all(dir.join("runs"))?;
            write_text(&dir.join("runs"), "r.json", "{}")?;
            let during = listed(&dir);
            assert_eq!(during, format!("{IN_PROGRESS}\na.csv\nruns\n"));
            Ok(())
        })
        .unwrap();
        assert_eq!(listed(&dir), "a.csv\nruns\n");
        // As a SIGKILL leaves it: in progress, listing what it had created.
        std::fs::write(dir.join(MANIFEST), format!("{IN_PROGRESS}\na.csv\nruns\n")).unwrap();
        std::fs::write(dir.join("notes.txt"), "mine").unwrap();
        in_out_dir(&dir, || write_text(&dir, "b.csv", "2\n").map(|_| ())).unwrap();
        assert!(!dir.join("a.csv").exists() && !dir.join("runs").exists());
        assert_eq!(
            std::fs::read_to_string(dir.join("notes.txt")).unwrap(),
            "mine"
        );
        assert_eq!(listed(&dir), "b.csv\n");
    }

    #[test]
    fn a_file_added_while_a_command_runs_is_neither_listed_nor_removed() {
        let dir = scratch("during").join("out");
        in_out_dir(&dir, || {
            std::fs::write(dir.join("notes.txt"), "mine")?;
            write_text(&dir, "a.csv", "1\n").map(|_| ())
        })
        .unwrap();
        assert_eq!(listed(&dir), "a.csv\n");
        in_out_dir(&dir, || Ok(())).unwrap();
        assert!(dir.join("notes.txt").exists() && !dir.join("a.csv").exists());
    }

    #[test]
    fn a_failed_command_removes_what_it_wrote_and_keeps_a_users_file() {
        let dir = scratch("failed").join("out");
        let r: Result<()> = in_out_dir(&dir, || {
            std::fs::write(dir.join("notes.txt"), "mine")?;
            write_text(&dir, "a.csv", "1\n")?;
            anyhow::bail!("boom")
        });
        assert!(r.is_err());
        assert!(!dir.join("a.csv").exists());
        assert!(dir.join("notes.txt").exists(), "the user's file went");
        // Nothing of fipm's is left for a folder it created and failed in.
        let r: Result<()> = in_out_dir(&dir.join("new"), || {
            write_text(&dir.join("new"), "a.csv", "1\n")?;
            anyhow::bail!("boom")
        });
        assert!(r.is_err() && !dir.join("new").exists());
    }

    #[test]
    fn an_old_in_progress_manifest_removes_only_partials() {
        let dir = scratch("old");
        std::fs::write(dir.join(MANIFEST), format!("{IN_PROGRESS_OLD}\n")).unwrap();
        std::fs::write(dir.join("notes.txt"), "mine").unwrap();
        std::fs::write(dir.join(".a.csv.1-0.partial"), "x").unwrap();
        in_out_dir(&dir, || Ok(())).unwrap();
        assert!(dir.join("notes.txt").exists());
        assert!(!dir.join(".a.csv.1-0.partial").exists());
    }

    #[test]
    fn an_out_that_is_holds_or_lies_inside_an_input_is_refused() {
        let dir = scratch("overlap");
        let a = dir.join("a");
        std::fs::create_dir_all(&a).unwrap();
        for (out, word) in [
            (a.clone(), "is"),
            (dir.clone(), "holds"),
            (a.join("x"), "lies inside"),
            (dir.join("a/../a"), "is"),
        ] {
            let e = refuse_out_over_inputs(&out, &[&dir.join("b"), &a]).unwrap_err();
            assert!(e.to_string().contains(word), "{out:?}: {e}");
        }
        refuse_out_over_inputs(&dir.join("c"), &[&a]).unwrap();
        refuse_out_over_inputs(&dir.join("ab"), &[&a]).unwrap();
    }
}
