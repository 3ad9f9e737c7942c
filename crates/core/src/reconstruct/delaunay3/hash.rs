//! Hash maps and sets for integer keys (tetrahedra and faces by their sorted corners,
//! edges): a multiplicative hash. They are looked up, never iterated, so their order
//! cannot reach the output.

use std::collections::{HashMap, HashSet};
use std::hash::{BuildHasherDefault, Hasher};

/// A multiplicative hash for integer keys.
#[derive(Default)]
pub struct IntHasher(u64);

impl Hasher for IntHasher {
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(u64::from(b));
        }
    }
    fn write_u64(&mut self, x: u64) {
        self.0 = (self.0.rotate_left(5) ^ x).wrapping_mul(0x517C_C1B7_2722_0A95);
    }
    fn write_u128(&mut self, x: u128) {
        self.write_u64(x as u64);
        self.write_u64((x >> 64) as u64);
    }
    fn finish(&self) -> u64 {
        self.0 ^ (self.0 >> 29)
    }
}

/// A map with integer keys.
pub type Map<K, V> = HashMap<K, V, BuildHasherDefault<IntHasher>>;

/// A set of integer keys.
pub type Set<K> = HashSet<K, BuildHasherDefault<IntHasher>>;
