//! Where the model files are found at run time, so that a copied or installed binary works
//! from a checkout and says where it looked when it cannot.
//!
//! Searched in order: `$FIPM_MODELS` (a folder), `./models` in the working directory, then
//! `models/` beside the executable and beside each of its ancestors (a `target/release/fipm`
//! finds the checkout's), then the folder a program set with [`set_fallback`] (the Python
//! package's: the checkout it was built from, since its executable is Python's).

use std::path::{Path, PathBuf};

use anyhow::{Result, bail};

/// The biped's model file.
pub const BIPED: &str = "biped.xml";

/// The environment variable naming a models folder.
pub const ENV: &str = "FIPM_MODELS";

/// The folder searched last, when a program set one ([`set_fallback`]).
static FALLBACK: std::sync::RwLock<Option<PathBuf>> = std::sync::RwLock::new(None);

/// Searches `dir` last, after `$FIPM_MODELS`, `./models` and the executable's folders: for a
/// program whose executable is not fipm's (the Python package, which sets its checkout's
/// `models/`). A model found earlier on the path is still found first, under the same name.
pub fn set_fallback(dir: PathBuf) {
    *FALLBACK.write().unwrap_or_else(|e| e.into_inner()) = Some(dir);
}

/// The folders searched, in order.
pub fn search_path() -> Vec<PathBuf> {
    let mut dirs = Vec::new();
    if let Some(d) = std::env::var_os(ENV) {
        dirs.push(PathBuf::from(d));
    }
    dirs.push(PathBuf::from("models"));
    if let Ok(exe) = std::env::current_exe() {
        let exe = exe.canonicalize().unwrap_or(exe);
        dirs.extend(exe.ancestors().skip(1).map(|a| a.join("models")));
    }
    if let Some(d) = FALLBACK.read().unwrap_or_else(|e| e.into_inner()).clone() {
        dirs.push(d);
    }
    dirs
}

/// The first `file` on the search path.
pub fn find(file: &str) -> Result<PathBuf> {
    let dirs = search_path();
    if let Some(p) = dirs.iter().map(|d| d.join(file)).find(|p| p.is_file()) {
        return Ok(p);
    }
    let looked: Vec<String> = dirs.iter().map(|d| d.display().to_string()).collect();
    bail!(
        "cannot find the model {file}: looked in {} (give --model PATH, set {ENV} to the models folder, or run from the checkout)",
        looked.join(", ")
    )
}

/// `given` if there is one, else [`find`]`(file)`.
pub fn resolve(given: Option<&Path>, file: &str) -> Result<PathBuf> {
    match given {
        Some(p) => Ok(p.to_path_buf()),
        None => find(file),
    }
}

/// A content hash of the model file at `path` and of every file it includes, recursively
/// (`<include file="..."/>`, relative to the including file): what a study's identity needs
/// to tell an edited model from the one its records ran. FNV-1a, 16 hex digits.
pub fn content_hash(path: &Path) -> Result<String> {
    fn add(path: &Path, text: &mut Vec<u8>, depth: usize) -> Result<()> {
        if depth > 16 {
            bail!("{}: includes nest deeper than 16 files", path.display());
        }
        let bytes = std::fs::read(path)
            .map_err(|e| anyhow::anyhow!("cannot read the model {}: {e}", path.display()))?;
        text.extend_from_slice(path.file_name().unwrap_or_default().as_encoded_bytes());
        text.extend_from_slice(&bytes);
        let xml = String::from_utf8_lossy(&bytes);
        let dir = path.parent().unwrap_or(Path::new("."));
        for part in xml.split("<include").skip(1) {
            let Some(rest) = part.split("file=\"").nth(1) else {
                continue;
            };
            if let Some(name) = rest.split('"').next() {
                add(&dir.join(name), text, depth + 1)?;
            }
        }
        Ok(())
    }
    let mut text = Vec::new();
    add(path, &mut text, 0)?;
    Ok(crate::hash::hex(&text))
}
