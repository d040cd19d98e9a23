//! Content hashes that name things across machines and versions: runs, studies, models.
//! A leaf.

/// FNV-1a, 64 bits: stable names for runs and studies across machines and versions.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h = Fnv::new();
    h.write(bytes);
    h.finish()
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
