//! A fatal MuJoCo error ends the process at once: message on stderr, exit status 70, the
//! run's half-written files removed, and no exit-time teardown (atexit handlers, C++ static
//! destructors) that could pull MuJoCo's globals from under other threads still inside it.
//!
//! The test re-runs this test binary as a child that raises the error, since the handler
//! ends the process it runs in.

use std::ffi::{CString, c_int};
use std::path::Path;
use std::process::Command;

use fipm::mujoco::{Model, handlers};
use fipm::trace::CsvFile;

const MODEL: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/models/biped.xml");
const CHILD: &str = "FIPM_FATAL_CHILD_DIR";

unsafe extern "C" {
    fn atexit(f: extern "C" fn()) -> c_int;
}

extern "C" fn at_exit() {
    eprintln!("atexit handler ran");
}

/// The child: only acts when the parent set `FIPM_FATAL_CHILD_DIR`.
#[test]
fn child_raises_a_fatal_error() {
    let Some(dir) = std::env::var_os(CHILD) else {
        return;
    };
    let _model = Model::from_xml(MODEL).unwrap(); // installs our handlers
    let mut csv = CsvFile::create(Path::new(&dir), "trace.csv").unwrap();
    csv.row(&("t", 0.0)).unwrap();
    // SAFETY: registers a plain function with no captured state.
    assert_eq!(unsafe { atexit(at_exit) }, 0);
    let msg = CString::new("test: fatal error on purpose").unwrap();
    // SAFETY: mju_error takes a NUL-terminated printf format without conversions; our
    // handler never returns.
    unsafe { mujoco_rs_sys::mju_error(msg.as_ptr()) };
    unreachable!("mju_error returned");
}

#[test]
fn a_fatal_mujoco_error_ends_the_process_without_exit_time_teardown() {
    let dir = std::env::temp_dir().join(format!("fipm-fatal-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let out = Command::new(std::env::current_exe().unwrap())
        .args(["--exact", "child_raises_a_fatal_error", "--nocapture"])
        .env(CHILD, &dir)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        out.status.code(),
        Some(handlers::FATAL_EXIT_CODE),
        "stderr: {err}"
    );
    assert!(
        err.contains("fatal MuJoCo error: test: fatal error on purpose"),
        "{err}"
    );
    assert!(
        !err.contains("atexit handler ran"),
        "exit-time teardown ran: {err}"
    );
    let left: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
    assert!(left.is_empty(), "half-written files left: {left:?}");
    std::fs::remove_dir_all(dir).unwrap();
}
