//! SIGINT and SIGTERM: a command stopped from outside removes the files it was still
//! writing and exits 130 or 143 (128 + the signal) with one line saying so. What it had
//! finished stays; the folder's manifest, written before anything else, marks the rest as
//! fipm's, so the same command run again clears it and finishes the job.

use anyhow::{Context, Result};
use signal_hook::consts::{SIGINT, SIGTERM};
use signal_hook::iterator::Signals;

use crate::outdir::partials;

/// Starts the thread that waits for SIGINT and SIGTERM. Call once, first thing in `main`.
pub fn install() -> Result<()> {
    let mut signals = Signals::new([SIGINT, SIGTERM]).context("cannot watch SIGINT and SIGTERM")?;
    std::thread::Builder::new()
        .name("fipm-signals".into())
        .spawn(move || {
            if let Some(signal) = signals.forever().next() {
                let name = if signal == SIGINT { "SIGINT" } else { "SIGTERM" };
                partials::remove_partials_and_exit(128 + signal, |removed| {
                    eprintln!(
                        "fipm: stopped by {name}; removed {removed} unfinished file(s); run the same command again: a study resumes where it stopped, any other command starts over"
                    )
                });
            }
        })
        .context("cannot start the signal thread")?;
    Ok(())
}
