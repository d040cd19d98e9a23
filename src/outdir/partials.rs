//! The files, folders and child processes a command has under way, so that whatever stops
//! it (a signal, [`crate::interrupt`]; a fatal MuJoCo error, `mujoco::handlers`) removes
//! what is unfinished first: files being written ([`create_partial`], renamed or removed by
//! their writer, which then calls [`forget_partial`]), scratch folders ([`register_scratch`])
//! and the children that write such files ([`register_child`], ffmpeg). A leaf: std and libc
//! only.

use std::ffi::c_int;
use std::path::PathBuf;
use std::sync::Mutex;

static PARTIAL_FILES: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());
/// Child processes writing this process's partial files (ffmpeg): stopped before the files
/// are removed, so that none creates its file again after the removal.
static CHILDREN: Mutex<Vec<u32>> = Mutex::new(Vec::new());
/// Scratch folders of this process (`fipm bench --study`'s), removed whole like the files.
static SCRATCH_DIRS: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Creates the file `path` and registers it as being written, to be deleted if MuJoCo
/// aborts the process or a signal stops it. Both under the list's lock, so that a signal
/// ([`remove_partials_and_exit`]) sees either no file or a registered one, never a file it
/// does not know. The file must not exist, and a symbolic link there is not followed
/// ([`create_new`]).
pub fn create_partial(path: PathBuf) -> std::io::Result<std::fs::File> {
    let mut files = PARTIAL_FILES.lock().unwrap_or_else(|e| e.into_inner());
    let file = create_new(&path)?;
    files.push(path);
    Ok(file)
}

/// Creates `path`, which must not exist: never through a symbolic link (O_CREAT | O_EXCL
/// fails on one, dangling or not; O_NOFOLLOW says so once more) and never over a file that
/// is there. Anyone who may write an output folder could otherwise plant a link at a name
/// fipm is about to create and make it write any file the user may write.
pub fn create_new(path: &std::path::Path) -> std::io::Result<std::fs::File> {
    use std::os::unix::fs::OpenOptionsExt;
    std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .custom_flags(libc::O_NOFOLLOW)
        .open(path)
}

/// Registers a scratch folder of this process, to be removed with everything in it if MuJoCo
/// aborts the process or a signal stops it.
pub fn register_scratch(dir: PathBuf) {
    SCRATCH_DIRS
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .push(dir);
}

/// Registers a child process (by pid) to be stopped if a signal stops this one.
pub fn register_child(pid: u32) {
    CHILDREN.lock().unwrap_or_else(|e| e.into_inner()).push(pid);
}

/// Forgets a child registered by [`register_child`] (it was waited for).
pub fn forget_child(pid: u32) {
    CHILDREN
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .retain(|&p| p != pid);
}

/// Kills the registered children and waits for `kill` to have sent it (the signal thread's
/// path, where starting a process is allowed).
fn kill_children() {
    if let Ok(children) = CHILDREN.try_lock() {
        for pid in children.iter() {
            let _ = std::process::Command::new("kill")
                .args(["-KILL", &pid.to_string()])
                .status();
        }
    }
}

/// Forgets a folder registered by [`register_scratch`] (its owner removed it).
pub fn forget_scratch(dir: &std::path::Path) {
    SCRATCH_DIRS
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .retain(|p| p != dir);
}

/// Removes the registered scratch folders. Never blocks.
fn remove_scratch() {
    if let Ok(dirs) = SCRATCH_DIRS.try_lock() {
        for d in dirs.iter() {
            let _ = std::fs::remove_dir_all(d);
        }
    }
}

/// Forgets a file registered by [`create_partial`] (it was renamed or removed).
pub fn forget_partial(path: &std::path::Path) {
    PARTIAL_FILES
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .retain(|p| p != path);
}

/// Removes every file registered by [`create_partial`] and not yet forgotten; returns how
/// many were there. Never blocks: the thread that holds the list may be the one stopped.
pub fn remove_partials() -> usize {
    remove_scratch();
    match PARTIAL_FILES.try_lock() {
        Ok(files) => {
            for f in files.iter() {
                let _ = std::fs::remove_file(f);
            }
            files.len()
        }
        Err(_) => 0,
    }
}

/// Removes every registered file and ends the process with `status`, holding the list's lock
/// to the end, so that no file is created after the removal (a thread creating one waits on
/// the lock until the process is gone). For the signal thread, which may
/// wait: the threads holding the lock only create, register or forget a file.
pub fn remove_partials_and_exit(status: i32, say: impl FnOnce(usize)) -> ! {
    // First the children that write partial files (ffmpeg): a child still running could
    // create its file again after it was removed.
    kill_children();
    let files = PARTIAL_FILES.lock().unwrap_or_else(|e| e.into_inner());
    for f in files.iter() {
        let _ = std::fs::remove_file(f);
    }
    remove_scratch();
    say(files.len());
    exit_now(status)
}

/// Ends the process at once with `status`, running no atexit handlers and no C++ static
/// destructors, after flushing nothing (stderr is unbuffered).
pub fn exit_now(status: i32) -> ! {
    // SAFETY: `_exit` takes no pointers and never returns. Unlike `exit`, it runs no atexit
    // handlers and no C++ static destructors, so it cannot tear down MuJoCo's globals under
    // another thread (a sweep worker) that is still inside MuJoCo; those threads simply stop
    // with the process.
    unsafe { _exit(status) }
}

unsafe extern "C" {
    /// POSIX `_exit`: ends the process at once, without atexit handlers or C++ static
    /// destructors.
    fn _exit(status: c_int) -> !;
}
