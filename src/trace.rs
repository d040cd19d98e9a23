//! Output files that appear only when complete.
//!
//! Each file is written as `DIR/.NAME.partial` and renamed to `DIR/NAME` by
//! [`AtomicFile::commit`]; dropped uncommitted (an error, a fall-through, a panic) it is
//! removed, so a failed or killed run never leaves a file that looks finished.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

use crate::mujoco::handlers;

/// A file being written in place of `path`; removed on drop unless committed.
pub struct AtomicFile {
    partial: PathBuf,
    path: PathBuf,
    committed: bool,
}

impl AtomicFile {
    /// Starts writing `dir/name`; returns the guard and the open partial file.
    pub fn create(dir: &Path, name: &str) -> Result<(Self, File)> {
        let path = dir.join(name);
        let partial = dir.join(format!(".{name}.partial"));
        let file = File::create(&partial).with_context(|| {
            format!(
                "cannot write in output folder {} (check it exists and is writable, or pick another --out)",
                dir.display()
            )
        })?;
        handlers::register_partial(partial.clone());
        Ok((
            AtomicFile {
                partial,
                path,
                committed: false,
            },
            file,
        ))
    }

    /// Syncs `file` (the one [`AtomicFile::create`] returned, fully written) and renames it
    /// into place.
    pub fn commit(mut self, file: File) -> Result<PathBuf> {
        file.sync_all()
            .with_context(|| format!("cannot sync {}", self.partial.display()))?;
        drop(file);
        std::fs::rename(&self.partial, &self.path)
            .with_context(|| format!("cannot rename into {}", self.path.display()))?;
        handlers::forget_partial(&self.partial);
        self.committed = true;
        Ok(self.path.clone())
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_file(&self.partial);
            handlers::forget_partial(&self.partial);
        }
    }
}

/// Writes a serializable value as pretty JSON, atomically.
pub fn write_json<T: serde::Serialize>(dir: &Path, name: &str, value: &T) -> Result<PathBuf> {
    let (guard, file) = AtomicFile::create(dir, name)?;
    let mut out = BufWriter::new(file);
    serde_json::to_writer_pretty(&mut out, value)?;
    out.write_all(b"\n")?;
    let file = out.into_inner().map_err(|e| e.into_error())?;
    guard.commit(file)
}

/// A CSV file of rows of one type, header from the field names, written atomically.
/// Rows stream through a fixed buffer, so memory stays flat however long the run.
pub struct CsvFile {
    guard: AtomicFile,
    csv: csv::Writer<File>,
}

impl CsvFile {
    /// Starts `dir/name`.
    pub fn create(dir: &Path, name: &str) -> Result<Self> {
        let (guard, file) = AtomicFile::create(dir, name)?;
        let csv = csv::WriterBuilder::new()
            .buffer_capacity(1 << 16)
            .from_writer(file);
        Ok(CsvFile { guard, csv })
    }

    /// Appends one row.
    pub fn row<T: serde::Serialize>(&mut self, row: &T) -> Result<()> {
        self.csv.serialize(row)?;
        Ok(())
    }

    /// Finishes the file.
    pub fn commit(self) -> Result<PathBuf> {
        let file = self
            .csv
            .into_inner()
            .map_err(|e| anyhow::anyhow!("cannot flush CSV: {}", e.error()))?;
        self.guard.commit(file)
    }
}

/// Creates the output folder if needed and checks it is writable now, before any simulation.
pub fn prepare_out_dir(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| {
        format!(
            "cannot create output folder {} (check the parent exists and is writable, or pick another --out)",
            dir.display()
        )
    })?;
    drop(AtomicFile::create(dir, "write-check")?);
    Ok(())
}

/// Runs `f`, which writes into `dir`; if it fails and `dir` did not exist before, removes
/// `dir` again, so that a failed command leaves nothing behind.
pub fn in_out_dir<T>(dir: &Path, f: impl FnOnce() -> Result<T>) -> Result<T> {
    let existed = dir.exists();
    let result = f();
    if result.is_err() && !existed {
        let _ = std::fs::remove_dir_all(dir);
    }
    result
}
