//! A stable 64-bit fingerprint (FNV-1a) of some content: a study's inputs and its point set
//! (recorded in every output so that shards of different studies are never merged), the robot
//! and request a stored plan answers ([`crate::validate::run::PlanStore`]). FNV-1a is defined by its
//! two constants, so a fingerprint is the same on every machine and with every Rust version
//! (unlike `std`'s `DefaultHasher`); it guards against mistakes, not against forgery.

/// FNV-1a, 64 bits.
#[derive(Debug, Clone)]
pub struct Fingerprint(u64);

impl Default for Fingerprint {
    fn default() -> Self {
        Self::new()
    }
}

const OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
const PRIME: u64 = 0x0000_0100_0000_01b3;

/// FNV-1a over `bytes` from state `h`.
fn fnv1a(mut h: u64, bytes: &[u8]) -> u64 {
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(PRIME);
    }
    h
}

impl Fingerprint {
    pub fn new() -> Self {
        Fingerprint(OFFSET)
    }

    /// Adds `bytes`, preceded by their length (so that ("ab", "c") ≠ ("a", "bc")).
    pub fn add(&mut self, bytes: &[u8]) {
        self.0 = fnv1a(self.0, &(bytes.len() as u64).to_le_bytes());
        self.0 = fnv1a(self.0, bytes);
    }

    /// The hash.
    pub fn value(&self) -> u64 {
        self.0
    }

    /// 16 hex digits.
    pub fn hex(&self) -> String {
        format!("{:016x}", self.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a_reference_values() {
        // The FNV reference test vectors (Fowler, Noll, Vo): FNV-1a 64 of "" and of "a".
        assert_eq!(fnv1a(OFFSET, b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a(OFFSET, b"a"), 0xaf63_dc4c_8601_ec8c);
        let (mut x, mut y) = (Fingerprint::new(), Fingerprint::new());
        x.add(b"ab");
        x.add(b"c");
        y.add(b"a");
        y.add(b"bc");
        assert_ne!(x.hex(), y.hex());
    }
}
