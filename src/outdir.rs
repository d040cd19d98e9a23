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

/// Where `dir/name` is written before it is renamed into place: `.NAME.PID-N.partial`, unique
/// per writer (two threads or processes writing one name never share a file), and a name
/// [`is_partial`] knows, so that whatever stops the writer, the next command removes it.
pub fn partial_path(dir: &Path, name: &str) -> PathBuf {
    static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    dir.join(format!(
        ".{name}.{}-{n}{PARTIAL_SUFFIX}",
        std::process::id()
    ))
}

pub mod partials;

pub use partials::create_new;

/// What to tell the user when [`create_new`] of `path` failed with `e`.
pub fn create_new_error(path: &Path, e: &std::io::Error) -> String {
    if e.kind() == std::io::ErrorKind::AlreadyExists {
        format!(
            "{} already exists and fipm did not make it (a file or a symbolic link put there while fipm writes the folder); fipm creates its files only where nothing is, so remove it and run again",
            path.display()
        )
    } else {
        format!(
            "cannot create {} (check the folder exists and is writable, and the disk is not full, or pick another --out)",
            path.display()
        )
    }
}

/// Writes `text` to `dir/name` whole: beside it first ([`partial_path`], created by
/// [`create_new`] and registered for removal on a signal), then renamed into place; on any
/// failure the partial file goes too, so a full disk leaves nothing behind.
fn write_text(dir: &Path, name: &str, text: &str) -> Result<()> {
    let path = dir.join(name);
    let partial = partial_path(dir, name);
    let file = partials::create_partial(partial.clone())
        .map_err(|e| anyhow::anyhow!(create_new_error(&partial, &e)))?;
    let written = (|| {
        let mut file = file;
        file.write_all(text.as_bytes())?;
        drop(file);
        std::fs::rename(&partial, &path)
    })();
    if written.is_err() {
        let _ = std::fs::remove_file(&partial);
    }
    partials::forget_partial(&partial);
    written.with_context(|| format!("cannot write {}", path.display()))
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
    file: File,
}

impl Drop for DirLock {
    /// Unlocks before the file closes: a lock belongs to the open file, which a child this
    /// process is spawning at that moment (another thread's, between its fork and its exec)
    /// also holds, and closing this copy alone would leave the folder locked until that
    /// child execs; the next command on the folder, in this process too, was refused.
    fn drop(&mut self) {
        let _ = self.file.unlock();
    }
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
    // Never through a link (O_NOFOLLOW: a planted `.fipm-lock` link would make fipm create
    // a file wherever it points) and never blocking on a FIFO put there (O_NONBLOCK); the
    // lock file is kept between commands, so it is opened if it is there.
    use std::os::unix::fs::OpenOptionsExt;
    let file = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .custom_flags(libc::O_NOFOLLOW | libc::O_NONBLOCK)
        .open(&path)
        .map_err(|e| {
            if path.is_symlink() {
                anyhow::anyhow!(
                    "{} is a symbolic link, not fipm's lock file; fipm follows no link it writes in an output folder: remove it and run again",
                    path.display()
                )
            } else {
                anyhow::Error::new(e)
                    .context(format!("cannot open the lock file {}", path.display()))
            }
        })?;
    if !file.metadata().is_ok_and(|m| m.is_file()) {
        anyhow::bail!(
            "{} is not a regular file, so not fipm's lock file; remove it and run again",
            path.display()
        );
    }
    match file.try_lock() {
        Ok(()) => Ok(DirLock { file }),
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
        // The earlier manifest was removed with the outputs it listed: a file there now
        // (a link planted meanwhile) is not fipm's, and is neither followed nor replaced.
        let mut manifest =
            create_new(&path).map_err(|e| anyhow::anyhow!(create_new_error(&path, &e)))?;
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
/// grows by each name `f` creates (`register`), so a command stopped half-way leaves a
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
    let manifest = dir.join(MANIFEST);
    if manifest.is_symlink() || (manifest.exists() && !manifest.is_file()) {
        // Read through, a link would list another file's lines as names to remove (or block
        // on a FIFO): fipm writes its manifest as a plain file only.
        anyhow::bail!(
            "{} is not a regular file, so not a manifest fipm wrote (a symbolic link?); remove it, or pick another --out",
            manifest.display()
        );
    }
    if manifest.exists() {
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

/// The rule for a single-file `--out` (`fipm render --out FILE.mp4`), which has no manifest
/// of its own: fipm cannot tell a file it wrote from a user's, so a name that is taken (a
/// file, a link, anything) is refused unless `replace` (`--force`) says to replace it; a
/// folder is refused either way. The file is then linked into place, which fails if the name
/// was taken meanwhile ([`crate::trace::AtomicFile::commit_new`]).
pub fn refuse_existing_file(path: &Path, replace: bool) -> Result<()> {
    match std::fs::symlink_metadata(path) {
        Err(_) => Ok(()),
        Ok(m) if m.is_dir() => anyhow::bail!(
            "--out {} is a folder; give a file name (e.g. {}/video.mp4)",
            path.display(),
            path.display()
        ),
        Ok(_) if replace => Ok(()),
        Ok(_) => anyhow::bail!(
            "--out {} exists, and fipm replaces no single file it cannot tell it wrote (such a file has no manifest); remove it, pick another --out, or give --force to replace it",
            path.display()
        ),
    }
}

/// The device and inode of `path` (followed if a link), if it exists: what says two paths
/// are one file or folder, however they are spelt (a symbolic link, `..`, a bind mount).
fn identity(path: &Path) -> Option<(u64, u64)> {
    use std::os::unix::fs::MetadataExt;
    std::fs::metadata(path).ok().map(|m| (m.dev(), m.ino()))
}

/// The identities of `path` and of every folder above it, nearest first; the part of the
/// path that does not exist yet has none.
fn identity_chain(path: &Path) -> Vec<(u64, u64)> {
    resolved(path).ancestors().filter_map(identity).collect()
}

/// Refuses an output path that is one of `inputs` (folders or files a command reads), holds
/// one, or lies inside one: writing it would first clear files the command is about to read,
/// or put its outputs among a run's own. Compared by device and inode, so that a link, a
/// `..` or a bind mount of an input is that input. Checked before anything is touched.
pub fn refuse_out_over_inputs(out: &Path, inputs: &[&Path]) -> Result<()> {
    refuse_dangling_parent(out)?;
    let out_chain = identity_chain(out);
    let out_id = identity(out);
    for input in inputs {
        let Some(i) = identity(input) else {
            continue;
        };
        let relation = if out_id == Some(i) {
            "is"
        } else if out_id.is_some_and(|o| identity_chain(input).contains(&o)) {
            "holds"
        } else if out_chain.contains(&i) {
            "lies inside"
        } else {
            continue;
        };
        anyhow::bail!(
            "--out {} {relation} the input {}: writing it would clear or mix with the files this command reads; pick an --out that is, holds and lies inside none of its inputs",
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
        // A file input inside the out folder (`run --out w --from w/state-2000ms.fipm`).
        std::fs::write(a.join("state.fipm"), "x").unwrap();
        let e = refuse_out_over_inputs(&a, &[&a.join("state.fipm")]).unwrap_err();
        assert!(e.to_string().contains("holds"), "{e}");
    }

    #[test]
    fn a_link_planted_at_a_partial_the_lock_or_the_manifest_is_never_followed() {
        let dir = scratch("links");
        let outside = scratch("links-outside");
        // Every partial name the next write of x.csv may take, each a dangling link out.
        let pid = std::process::id();
        for n in 0..10_000 {
            let at = dir.join(format!(".x.csv.{pid}-{n}{PARTIAL_SUFFIX}"));
            std::os::unix::fs::symlink(outside.join(format!("p{n}")), at).unwrap();
        }
        let e = write_text(&dir, "x.csv", "1\n").unwrap_err();
        assert!(e.to_string().contains("already exists"), "{e}");
        assert!(!dir.join("x.csv").exists());
        // The lock and the manifest, planted in folders fipm wrote before.
        let locked = scratch("links-lock");
        in_out_dir(&locked, || Ok(())).unwrap();
        std::fs::remove_file(locked.join(LOCK)).unwrap();
        std::os::unix::fs::symlink(outside.join("lock"), locked.join(LOCK)).unwrap();
        let e = in_out_dir(&locked, || Ok(())).unwrap_err();
        assert!(e.to_string().contains("symbolic link"), "{e}");
        let listed = scratch("links-manifest");
        in_out_dir(&listed, || Ok(())).unwrap();
        std::fs::remove_file(listed.join(MANIFEST)).unwrap();
        std::os::unix::fs::symlink(outside.join("manifest"), listed.join(MANIFEST)).unwrap();
        let e = in_out_dir(&listed, || Ok(())).unwrap_err();
        assert!(e.to_string().contains("not a regular file"), "{e}");
        let made: Vec<_> = std::fs::read_dir(&outside).unwrap().collect();
        assert!(made.is_empty(), "fipm wrote outside its folder: {made:?}");
    }

    #[test]
    fn a_failed_final_manifest_leaves_no_partial_and_its_name_is_one() {
        assert!(is_partial(
            &partial_path(Path::new("d"), MANIFEST)
                .file_name()
                .unwrap()
                .to_string_lossy()
        ));
        let dir = scratch("final");
        // The manifest's rename fails (a folder took its name, as a full disk fails its
        // write): the command fails, and leaves no partial the next one would not remove.
        let r = in_out_dir(&dir, || {
            write_text(&dir, "a.csv", "1\n")?;
            std::fs::remove_file(dir.join(MANIFEST))?;
            std::fs::create_dir_all(dir.join(MANIFEST).join("x"))?;
            Ok(())
        });
        assert!(r.is_err());
        let left: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(PARTIAL_SUFFIX))
            .collect();
        assert!(left.is_empty(), "{left:?}");
    }

    #[test]
    fn a_bind_mount_of_an_input_is_that_input() {
        let dir = scratch("bind");
        let (a, b) = (dir.join("a"), dir.join("b"));
        std::fs::create_dir_all(a.join("run")).unwrap();
        std::fs::create_dir_all(&b).unwrap();
        let mounted = std::process::Command::new("mount")
            .args(["--bind"])
            .args([&a, &b])
            .stderr(std::process::Stdio::null())
            .status()
            .is_ok_and(|s| s.success());
        if !mounted {
            // Binding needs root (CAP_SYS_ADMIN): elsewhere the path cases above stand in.
            eprintln!("skipped: cannot bind-mount here");
            return;
        }
        let results = [
            refuse_out_over_inputs(&b, &[&a]).map_err(|e| e.to_string()),
            refuse_out_over_inputs(&b.join("run"), &[&a]).map_err(|e| e.to_string()),
            refuse_out_over_inputs(&b, &[&a.join("run")]).map_err(|e| e.to_string()),
        ];
        let _ = std::process::Command::new("umount").arg(&b).status();
        for (r, word) in results.iter().zip(["is", "lies inside", "holds"]) {
            assert!(r.as_ref().is_err_and(|e| e.contains(word)), "{r:?}");
        }
    }
}
