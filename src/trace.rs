//! Output files that appear only when complete.
//!
//! Each file is written as `DIR/.NAME.PID-N.partial` (unique per writer) and renamed to
//! `DIR/NAME` by [`AtomicFile::commit`]; dropped uncommitted (an error, a fall-through, a
//! panic) it is removed, and so is every one still open when a signal stops the command
//! (`crate::interrupt`), so a failed or stopped run never leaves a file that looks
//! finished. After a SIGKILL the next command into the folder removes them.
//!
//! Files are not synced to disk before the rename: the rename makes a
//! file appear complete to every process, whatever stops the command, and a sync only adds
//! survival of a kernel crash or power cut, at about 1 ms a file (8 ms of a 5 s run, 2 points
//! of its speed, `fipm bench`). After such a crash a file may be empty or short: a run
//! record then fails its checksum and a summary does not parse, each an error naming the
//! file; runs are deterministic, so rerunning restores the same bytes.
//!
//! Numbers are written at the resolution they carry ([`crate::precision`]).

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::thread::JoinHandle;

use anyhow::{Context, Result};

use crate::outdir::partials;
pub use crate::precision::Format;
use crate::precision::{JSON_DIGITS, round_significant};

pub use crate::outdir::is_partial;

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
        // Listed in its folder's manifest before it exists: the next command may remove it.
        crate::outdir::register(&path)?;
        Self::create_unlisted(dir, name, path)
    }

    /// As [`AtomicFile::create`], not listed in any manifest (a file never committed).
    fn create_unlisted(dir: &Path, name: &str, path: PathBuf) -> Result<(Self, File)> {
        let partial = crate::outdir::partial_path(dir, name);
        // Created where nothing is, never through a link: see `create_new`.
        let file = partials::create_partial(partial.clone()).map_err(|e| {
            if e.kind() == std::io::ErrorKind::AlreadyExists {
                anyhow::anyhow!(crate::outdir::create_new_error(&partial, &e))
            } else {
                anyhow::Error::new(e).context(format!(
                    "cannot write in output folder {} (check it exists and is writable, or pick another --out)",
                    dir.display()
                ))
            }
        })?;
        Ok((
            AtomicFile {
                partial,
                path,
                committed: false,
            },
            file,
        ))
    }

    /// Closes `file` (the one [`AtomicFile::create`] returned, fully written) and renames it
    /// into place.
    pub fn commit(self, file: File) -> Result<PathBuf> {
        drop(file);
        self.rename_written()
    }

    /// As [`AtomicFile::commit`], but never over a file that is there by then (a single-file
    /// `--out` that appeared while it was written): linked into place, which fails on any
    /// existing name, then unlinked from its partial name.
    pub fn commit_new(mut self, file: File) -> Result<PathBuf> {
        drop(file);
        match std::fs::hard_link(&self.partial, &self.path) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => anyhow::bail!(
                "{} appeared while fipm wrote it, and fipm replaces no file it did not write; nothing was kept: move it away, or give --force",
                self.path.display()
            ),
            // A file system without hard links: the name was checked free up front.
            Err(_) if !self.path.exists() && !self.path.is_symlink() => {
                return self.rename_written();
            }
            Err(e) => {
                return Err(e).with_context(|| format!("cannot write {}", self.path.display()));
            }
        }
        let _ = std::fs::remove_file(&self.partial);
        partials::forget_partial(&self.partial);
        self.committed = true;
        Ok(self.path.clone())
    }

    /// Renames into place the partial file, written and closed.
    fn rename_written(mut self) -> Result<PathBuf> {
        std::fs::rename(&self.partial, &self.path)
            .with_context(|| format!("cannot rename into {}", self.path.display()))?;
        partials::forget_partial(&self.partial);
        self.committed = true;
        Ok(self.path.clone())
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_file(&self.partial);
            partials::forget_partial(&self.partial);
        }
    }
}

pub(crate) fn round_json(v: &mut serde_json::Value) {
    match v {
        serde_json::Value::Number(n) if n.is_f64() => {
            let x = round_significant(n.as_f64().expect("f64"), JSON_DIGITS);
            if let Some(r) = serde_json::Number::from_f64(x) {
                *n = r;
            }
        }
        serde_json::Value::Array(a) => a.iter_mut().for_each(round_json),
        serde_json::Value::Object(o) => o.values_mut().for_each(round_json),
        _ => {}
    }
}

/// Writes a serializable value as pretty JSON, atomically, floats to [`JSON_DIGITS`]
/// significant digits.
pub fn write_json<T: serde::Serialize>(dir: &Path, name: &str, value: &T) -> Result<PathBuf> {
    let mut json = serde_json::to_value(value)?;
    round_json(&mut json);
    let (guard, file) = AtomicFile::create(dir, name)?;
    let mut out = BufWriter::new(file);
    let ctx = || format!("cannot write {}", dir.join(name).display());
    serde_json::to_writer_pretty(&mut out, &json).with_context(ctx)?;
    out.write_all(b"\n").with_context(ctx)?;
    let file = out
        .into_inner()
        .map_err(|e| e.into_error())
        .with_context(ctx)?;
    guard.commit(file)
}

/// Writes `text` to `dir/name`, atomically.
pub fn write_text(dir: &Path, name: &str, text: &str) -> Result<PathBuf> {
    let (guard, mut file) = AtomicFile::create(dir, name)?;
    file.write_all(text.as_bytes())
        .with_context(|| format!("cannot write {}", dir.join(name).display()))?;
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

    /// Starts `dir/name` with its header row written now, so that a file no row reaches
    /// still says what its columns are; rows then carry no header of their own.
    pub fn create_with_header(dir: &Path, name: &str, header: &[&str]) -> Result<Self> {
        let (guard, file) = AtomicFile::create(dir, name)?;
        let mut csv = csv::WriterBuilder::new()
            .buffer_capacity(1 << 16)
            .has_headers(false)
            .from_writer(file);
        csv.write_record(header)
            .with_context(|| format!("cannot write {}", guard.path.display()))?;
        Ok(CsvFile { guard, csv })
    }

    /// Appends one row.
    pub fn row<T: serde::Serialize>(&mut self, row: &T) -> Result<()> {
        self.csv
            .serialize(row)
            .with_context(|| format!("cannot write {}", self.guard.path.display()))?;
        Ok(())
    }

    /// Appends one row of plain fields (a header, or values already formatted).
    pub fn record<I: AsRef<[u8]>>(&mut self, fields: impl IntoIterator<Item = I>) -> Result<()> {
        self.csv
            .write_record(fields)
            .with_context(|| format!("cannot write {}", self.guard.path.display()))?;
        Ok(())
    }

    /// Finishes the file.
    pub fn commit(self) -> Result<PathBuf> {
        let file = self.csv.into_inner().map_err(|e| {
            anyhow::anyhow!("cannot write {}: {}", self.guard.path.display(), e.error())
        })?;
        self.guard.commit(file)
    }
}

/// A CSV file of numeric rows, each column printed as its [`Format`] says, written
/// atomically: the per-tick files' path. A row is its values, copied as they are into a
/// block (no formatting, no allocation, no per-field code on the simulation's thread) that
/// a writer thread of the file's own prints ([`crate::precision::write_fixed`]) and writes:
/// the printing and the system calls run on another core. The bytes are those [`CsvFile`]
/// writes for the rounded values.
pub struct RowFile {
    guard: Option<AtomicFile>,
    /// Values a row has (the columns').
    columns: usize,
    block: Vec<f64>,
    to_writer: Option<SyncSender<Vec<f64>>>,
    recycled: Receiver<Vec<f64>>,
    writer: Option<JoinHandle<std::io::Result<()>>>,
}

/// Values a block holds (about 580 ticks of trace, 128 kB).
const BLOCK_VALUES: usize = 16 * 1024;

/// Blocks in flight to the writer thread, at most: the memory a file's rows can take while
/// the writer lags behind (about 0.5 MB).
const BLOCKS_IN_FLIGHT: usize = 4;

/// Whether `w` needs no CSV quoting.
fn is_plain(w: &str) -> bool {
    w.bytes()
        .all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-')
}

/// The writer thread: prints each block's rows and writes them, returning the blocks for
/// reuse, until the sending side closes; then flushes and closes the file.
fn write_blocks(
    file: File,
    formats: Vec<Format>,
    blocks: Receiver<Vec<f64>>,
    recycle: SyncSender<Vec<f64>>,
) -> std::io::Result<()> {
    let mut out = BufWriter::with_capacity(1 << 16, file);
    let mut text = Vec::with_capacity(1 << 16);
    for mut block in blocks {
        // Blocks hold whole rows.
        for row in block.chunks_exact(formats.len()) {
            for (i, (&x, format)) in row.iter().zip(&formats).enumerate() {
                if i > 0 {
                    text.push(b',');
                }
                match *format {
                    Format::Fixed(d) => crate::precision::write_fixed(&mut text, x, d),
                    Format::Word(words) => {
                        let word = words.get(x as usize).filter(|_| x == (x as usize) as f64);
                        let Some(word) = word else {
                            return Err(std::io::Error::other(format!(
                                "{x} in column {} is not the index of one of its words {words:?}",
                                i + 1
                            )));
                        };
                        text.extend_from_slice(word.as_bytes());
                    }
                }
            }
            text.push(b'\n');
        }
        out.write_all(&text)?;
        text.clear();
        block.clear();
        // The other side may have stopped taking blocks back; the block is then dropped.
        let _ = recycle.try_send(block);
    }
    out.into_inner().map_err(|e| e.into_error())?;
    Ok(())
}

impl RowFile {
    /// Starts `dir/name` with its header row: the columns' names, each printed as its
    /// format says.
    pub fn create(dir: &Path, name: &str, columns: &[(impl AsRef<str>, Format)]) -> Result<Self> {
        for (column, format) in columns {
            let words = match format {
                Format::Fixed(d) => {
                    anyhow::ensure!(
                        *d <= 6,
                        "{name}: column {} has {d} decimals, at most 6",
                        column.as_ref()
                    );
                    &[][..]
                }
                Format::Word(words) => words,
            };
            debug_assert!(is_plain(column.as_ref()) && words.iter().all(|w| is_plain(w)));
        }
        anyhow::ensure!(
            !columns.is_empty(),
            "{name}: a row file has at least one column"
        );
        let (guard, mut file) = AtomicFile::create(dir, name)?;
        let mut line = Vec::new();
        for (i, (h, _)) in columns.iter().enumerate() {
            if i > 0 {
                line.push(b',');
            }
            line.extend_from_slice(h.as_ref().as_bytes());
        }
        line.push(b'\n');
        file.write_all(&line)
            .with_context(|| format!("cannot write {}", guard.path.display()))?;
        let (to_writer, blocks) = sync_channel(BLOCKS_IN_FLIGHT);
        let (recycle, recycled) = sync_channel(BLOCKS_IN_FLIGHT + 1);
        let writer = std::thread::Builder::new()
            .name(format!("write {name}"))
            .spawn({
                let formats = columns.iter().map(|(_, f)| *f).collect();
                move || write_blocks(file, formats, blocks, recycle)
            })
            .context("cannot start a writer thread")?;
        Ok(RowFile {
            guard: Some(guard),
            columns: columns.len(),
            block: Vec::with_capacity(BLOCK_VALUES),
            to_writer: Some(to_writer),
            recycled,
            writer: Some(writer),
        })
    }

    /// Appends one row: a value for each column, in their order (a row of another length
    /// panics: it would shift every column after it).
    pub fn row(&mut self, values: &[f64]) -> Result<()> {
        assert_eq!(
            values.len(),
            self.columns,
            "a row of {} values in a file of {} columns",
            values.len(),
            self.columns
        );
        // Never grows the block (which would copy it): it leaves before a row would not fit.
        self.block.extend_from_slice(values);
        if self.block.len() + self.columns > BLOCK_VALUES {
            self.send()?;
        }
        Ok(())
    }

    /// Hands the current block to the writer thread and starts another.
    fn send(&mut self) -> Result<()> {
        let next = self
            .recycled
            .try_recv()
            .unwrap_or_else(|_| Vec::with_capacity(BLOCK_VALUES));
        let block = std::mem::replace(&mut self.block, next);
        let sent = self.to_writer.as_ref().expect("open").send(block);
        if sent.is_err() {
            // The writer stopped on an error: its result says which.
            self.finish()?;
            anyhow::bail!("cannot write {}", self.path().display());
        }
        Ok(())
    }

    fn path(&self) -> &Path {
        &self.guard.as_ref().expect("open").path
    }

    /// Closes the writer's input and waits for it to have written every row.
    fn finish(&mut self) -> Result<()> {
        drop(self.to_writer.take());
        let joined = self.writer.take().expect("one finish").join();
        let path = self.path().display().to_string();
        match joined {
            Ok(written) => written.with_context(|| format!("cannot write {path}")),
            Err(_) => anyhow::bail!("the writer of {path} panicked"),
        }
    }

    /// Finishes the file.
    pub fn commit(mut self) -> Result<PathBuf> {
        if !self.block.is_empty() {
            self.send()?;
        }
        self.finish()?;
        self.guard.take().expect("open").rename_written()
    }
}

impl Drop for RowFile {
    fn drop(&mut self) {
        // Uncommitted: the writer is stopped before the guard removes its file.
        if self.writer.is_some() {
            let _ = self.finish();
        }
    }
}

/// Creates the output folder if needed and checks it is writable now, before any simulation.
pub fn prepare_out_dir(dir: &Path) -> Result<()> {
    // A run folder inside a folder being written (a sweep's, Figure 7's) is listed before
    // it exists, as its files are.
    crate::outdir::register(dir)?;
    std::fs::create_dir_all(dir).with_context(|| {
        format!(
            "cannot create output folder {} (check the parent exists and is writable, or pick another --out)",
            dir.display()
        )
    })?;
    drop(AtomicFile::create_unlisted(
        dir,
        "write-check",
        dir.join("write-check"),
    )?);
    Ok(())
}

pub use crate::outdir::{DirLock, LOCK, MANIFEST, in_out_dir, lock_dir};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::precision::round_to;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("fipm-rowfile-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    const WORDS: [&str; 3] = ["D", "L", "R"];

    #[test]
    fn rows_print_as_the_csv_writer_prints_the_rounded_values_across_blocks() {
        let dir = scratch("bytes");
        let columns = [
            ("a", Format::Fixed(3)),
            ("w", Format::Word(&WORDS)),
            ("b", Format::Fixed(6)),
        ];
        let mut rows = RowFile::create(&dir, "rows.csv", &columns).unwrap();
        let mut csv = CsvFile::create(&dir, "csv.csv").unwrap();
        csv.record(["a", "w", "b"]).unwrap();
        // Enough rows for several blocks, values of every sign and size the files hold.
        let n = 3 * BLOCK_VALUES / columns.len() + 7;
        for i in 0..n {
            let x = (i as f64 * 0.618_034).sin() * 10f64.powi(i as i32 % 9 - 4);
            let y = -x / 7.0;
            let w = i % 3;
            rows.row(&[x, w as f64, y]).unwrap();
            let (x, y) = (round_to(x, 3), round_to(y, 6));
            csv.record([ryu_text(x), WORDS[w].to_string(), ryu_text(y)])
                .unwrap();
        }
        let (a, b) = (rows.commit().unwrap(), csv.commit().unwrap());
        let (a, b) = (std::fs::read(a).unwrap(), std::fs::read(b).unwrap());
        assert_eq!(a.iter().filter(|&&c| c == b'\n').count(), n + 1);
        assert!(a == b, "RowFile and CsvFile bytes differ");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// As the CSV writer serializes a double (ryu, NaN and inf spelled its way).
    fn ryu_text(x: f64) -> String {
        let mut w = csv::WriterBuilder::new()
            .has_headers(false)
            .from_writer(vec![]);
        w.serialize(x).unwrap();
        let s = String::from_utf8(w.into_inner().unwrap()).unwrap();
        s.trim_end().to_string()
    }

    #[test]
    fn a_value_that_is_no_word_is_an_error_and_leaves_no_file() {
        let dir = scratch("word");
        let mut rows = RowFile::create(&dir, "rows.csv", &[("w", Format::Word(&WORDS))]).unwrap();
        rows.row(&[1.0]).unwrap();
        rows.row(&[1.5]).unwrap();
        let e = format!("{:#}", rows.commit().unwrap_err());
        assert!(
            e.contains("rows.csv") && e.contains("1.5 in column 1"),
            "{e}"
        );
        let left: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
        assert!(left.is_empty(), "{left:?}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    #[should_panic(expected = "a row of 2 values in a file of 1 columns")]
    fn a_row_of_another_length_panics() {
        let dir = scratch("length");
        let mut rows = RowFile::create(&dir, "rows.csv", &[("a", Format::Fixed(1))]).unwrap();
        let _ = rows.row(&[1.0, 2.0]);
    }
}
