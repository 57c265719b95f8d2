//! Sets of fixed-width tuples of object indices (the arguments of ground atoms or of ground
//! actions of one schema), numbered in insertion order and stored back to back in one arena.
//!
//! Grounding creates millions of these; one allocation per tuple made building them, and
//! freeing them after a timeout, cost seconds. Here a tuple costs its width in `u32`s plus a
//! 4-byte hash-table entry.

use std::hash::{BuildHasher, Hasher};

/// A set of `width`-long `u32` tuples.
pub(crate) struct Tuples {
    width: usize,
    len: usize,
    arena: Vec<u32>,
    table: hashbrown::HashTable<u32>,
}

fn hash(t: &[u32]) -> u64 {
    let mut h = rustc_hash::FxBuildHasher.build_hasher();
    for &x in t {
        h.write_u32(x);
    }
    h.finish()
}

impl Tuples {
    /// An empty set of tuples of `width` entries.
    pub fn new(width: usize) -> Self {
        Tuples {
            width,
            len: 0,
            arena: Vec::new(),
            table: hashbrown::HashTable::new(),
        }
    }

    /// Number of tuples.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Tuple number `i` (in insertion order).
    #[inline]
    pub fn get(&self, i: usize) -> &[u32] {
        &self.arena[i * self.width..(i + 1) * self.width]
    }

    /// The number of tuple `t`, if present.
    pub fn find(&self, t: &[u32]) -> Option<usize> {
        let w = self.width;
        let arena = &self.arena;
        self.table
            .find(hash(t), |&i| {
                &arena[i as usize * w..(i as usize + 1) * w] == t
            })
            .map(|&i| i as usize)
    }

    /// Whether `t` is present.
    pub fn contains(&self, t: &[u32]) -> bool {
        self.find(t).is_some()
    }

    /// Inserts `t` (of the set's width) unless present; returns its number and whether it
    /// is new.
    pub fn insert(&mut self, t: &[u32]) -> (usize, bool) {
        debug_assert_eq!(t.len(), self.width);
        if let Some(i) = self.find(t) {
            return (i, false);
        }
        let i = self.len;
        self.arena.extend_from_slice(t);
        self.len += 1;
        let (arena, w) = (&self.arena, self.width);
        self.table.insert_unique(hash(t), i as u32, |&j| {
            hash(&arena[j as usize * w..(j as usize + 1) * w])
        });
        (i, true)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_in_insertion_order_and_finds_duplicates() {
        let mut t = Tuples::new(2);
        assert_eq!(t.insert(&[3, 1]), (0, true));
        assert_eq!(t.insert(&[1, 3]), (1, true));
        assert_eq!(t.insert(&[3, 1]), (0, false));
        assert_eq!((t.len(), t.get(1)), (2, &[1, 3][..]));
        assert!(t.contains(&[1, 3]) && !t.contains(&[1, 1]));
        let mut empty = Tuples::new(0);
        assert_eq!(empty.insert(&[]), (0, true));
        assert_eq!(empty.insert(&[]), (0, false));
        assert_eq!(empty.len(), 1);
    }
}
