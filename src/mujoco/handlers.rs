//! Replacements for MuJoCo's process-wide error and warning handlers.
//!
//! MuJoCo's defaults are unusable in a batch tool: the fatal handler prints and waits for
//! Enter, the warning handler appends to MUJOCO_LOG.TXT in the working folder. Ours report on
//! stderr, keep warnings for whoever asks, and on a fatal error remove the output files that
//! are still being written before exiting (their bookkeeping is the output folders' code,
//! `crate::outdir::partials`, a leaf this layer calls down into).

use std::cell::RefCell;
use std::ffi::{CStr, c_char};
use std::sync::Once;

use mujoco_rs_sys as sys;

use crate::outdir::partials;

static INSTALL: Once = Once::new();

thread_local! {
    // MuJoCo calls the warning handler on the thread that raised the warning, so a load on
    // one thread never collects the runtime warnings of a simulation on another.
    static WARNINGS: RefCell<Vec<String>> = const { RefCell::new(Vec::new()) };
}
/// Most warnings kept between two [`take_warnings`] calls; a diverging loop must not grow
/// memory without bound.
const MAX_WARNINGS: usize = 64;

/// Exit status after a fatal MuJoCo error (EX_SOFTWARE).
pub const FATAL_EXIT_CODE: i32 = 70;

/// Installs the handlers once per process. Called by every model load.
pub fn install() {
    INSTALL.call_once(|| {
        // SAFETY: both statics are plain function-pointer slots that MuJoCo reads before
        // each call; `Once` makes this the only write, before any model exists.
        unsafe {
            sys::mju_user_error = Some(on_error);
            sys::mju_user_warning = Some(on_warning);
        }
    });
}

/// Warnings raised on this thread since the last call, oldest first.
pub fn take_warnings() -> Vec<String> {
    WARNINGS.with(|w| std::mem::take(&mut *w.borrow_mut()))
}

fn message(msg: *const c_char) -> String {
    if msg.is_null() {
        return "(no message)".into();
    }
    // SAFETY: MuJoCo passes a NUL-terminated string that is valid during the callback.
    unsafe { CStr::from_ptr(msg) }
        .to_string_lossy()
        .into_owned()
}

extern "C" fn on_warning(msg: *const c_char) {
    let text = message(msg);
    // try_with: never panic inside a C callback, even during thread teardown.
    let _ = WARNINGS.try_with(|w| {
        let mut w = w.borrow_mut();
        if w.len() < MAX_WARNINGS {
            w.push(text);
        }
    });
}

extern "C" fn on_error(msg: *const c_char) {
    // MuJoCo requires this handler not to return, and unwinding into C is undefined, so the
    // only sound way out is to end the process, after removing half-written outputs.
    eprintln!("fipm: fatal MuJoCo error: {}", message(msg));
    partials::remove_partials();
    partials::exit_now(FATAL_EXIT_CODE)
}
