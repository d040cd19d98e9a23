//! Content hashes that name things across machines and versions: runs, studies, models.
//! A leaf.

/// FNV-1a, 64 bits: stable names for runs and studies across machines and versions.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h = Fnv::new();
    h.write(bytes);
    h.finish()
}

/// The running executable's identity: [`fnv1a`] of its content (`/proc/self/exe`, read
/// once), 16 hex digits; "unknown" if it cannot be read. It changes with any code a run
/// executes, a user's own controller in their own binary included, so that a study never
/// mixes records of two builds. Where fipm's code lives in a shared library instead (the
/// Python package's extension module, loaded by Python's executable), it is that library's
/// content.
pub fn executable() -> &'static str {
    static ID: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    ID.get_or_init(|| {
        let mut h = Fnv::new();
        let file = code_file().unwrap_or_else(|| "/proc/self/exe".into());
        let read = std::fs::File::open(file).and_then(|mut f| {
            use std::io::Read;
            let mut buf = vec![0u8; 1 << 16];
            loop {
                match f.read(&mut buf)? {
                    0 => return Ok(()),
                    n => h.write(&buf[..n]),
                }
            }
        });
        match read {
            Ok(()) => format!("{:016x}", h.finish()),
            Err(_) => "unknown".into(),
        }
    })
}

/// The shared library this code was loaded from, when it is not the executable (dladdr of
/// one of its functions); none for fipm's own binaries.
fn code_file() -> Option<std::path::PathBuf> {
    use std::os::unix::ffi::OsStrExt;
    let mut info = std::mem::MaybeUninit::<libc::Dl_info>::zeroed();
    // SAFETY: dladdr only reads the loader's tables; the address is one of this object's
    // functions and `info` is a valid, writable Dl_info.
    let found = unsafe { libc::dladdr(code_file as *const libc::c_void, info.as_mut_ptr()) };
    if found == 0 {
        return None;
    }
    // SAFETY: dladdr returned non-zero, so it filled `info` (zeroed before, so every field
    // is initialised either way).
    let info = unsafe { info.assume_init() };
    if info.dli_fname.is_null() {
        return None;
    }
    // SAFETY: dli_fname is a NUL-terminated string owned by the loader, valid while the
    // object stays loaded (this code is in it).
    let name = unsafe { std::ffi::CStr::from_ptr(info.dli_fname) };
    let path = std::path::PathBuf::from(std::ffi::OsStr::from_bytes(name.to_bytes()));
    let exe = std::fs::canonicalize("/proc/self/exe").ok()?;
    let lib = std::fs::canonicalize(&path).ok()?;
    (lib != exe).then_some(lib)
}

/// [`fnv1a`] of `bytes` as 16 hex digits.
pub fn hex(bytes: &[u8]) -> String {
    format!("{:016x}", fnv1a(bytes))
}

/// [`fnv1a`] fed in pieces: the same value as over their concatenation.
#[derive(Debug, Clone, Copy)]
pub struct Fnv(u64);

impl Default for Fnv {
    fn default() -> Self {
        Self::new()
    }
}

impl Fnv {
    /// Nothing fed yet.
    pub fn new() -> Self {
        Fnv(0xcbf2_9ce4_8422_2325)
    }

    /// Feeds `bytes`.
    pub fn write(&mut self, bytes: &[u8]) {
        self.0 = bytes.iter().fold(self.0, |h, &b| {
            (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
        });
    }

    /// The hash of everything fed.
    pub fn finish(&self) -> u64 {
        self.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fed_in_pieces_it_hashes_as_the_whole() {
        let mut h = Fnv::new();
        h.write(b"foot");
        h.write(b"ed pendulum");
        assert_eq!(h.finish(), fnv1a(b"footed pendulum"));
        assert_ne!(h.finish(), fnv1a(b"footed pendulum."));
    }
}
