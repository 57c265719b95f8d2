//! Packed states and the registry that numbers them.
//!
//! A state is a bit set over the task's facts, stored as `words` 64-bit words. The registry
//! keeps all states in one flat arena and finds duplicates through an open-addressing table
//! of (hash, id) pairs, 8 bytes per slot: a probe compares hashes in the table and reads the
//! arena only on a hash match, and growing the table moves the pairs without touching the
//! arena. Memory per state is its bits plus about 17 bytes; what tens of millions of states
//! (a breadth-first search over Hanoi 16) need, at one or two cache misses per lookup.

use std::hash::{BuildHasher, Hasher};

use crate::task::FactId;

/// Whether fact `f` is set in `state`.
#[inline]
pub fn has(state: &[u64], f: FactId) -> bool {
    state[(f >> 6) as usize] >> (f & 63) & 1 == 1
}

/// Sets fact `f`.
#[inline]
pub fn set(state: &mut [u64], f: FactId) {
    state[(f >> 6) as usize] |= 1 << (f & 63);
}

/// Clears fact `f`.
#[inline]
pub fn clear(state: &mut [u64], f: FactId) {
    state[(f >> 6) as usize] &= !(1 << (f & 63));
}

/// A state with `facts` set.
pub fn from_facts(words: usize, facts: &[FactId]) -> Vec<u64> {
    let mut s = vec![0u64; words];
    for &f in facts {
        set(&mut s, f);
    }
    s
}

/// Whether every fact set in `mask` is set in `state` (a goal test, with the goal as a mask).
#[inline]
pub fn covers(state: &[u64], mask: &[u64]) -> bool {
    state.iter().zip(mask).all(|(w, m)| w & m == *m)
}

/// Index of a state in a [`Registry`].
pub type StateId = u32;

/// All distinct states seen, numbered in order of first insertion.
pub struct Registry {
    words: usize,
    arena: Vec<u64>,
    /// (hash, id + 1) per slot; id + 1 == 0 marks an empty slot. A power of two long.
    slots: Vec<(u32, u32)>,
    /// log2 of the slot count.
    bits: u32,
    len: usize,
}

fn hash(state: &[u64]) -> u32 {
    let mut h = rustc_hash::FxBuildHasher.build_hasher();
    for &w in state {
        h.write_u64(w);
    }
    // The high half of a multiply mixes every bit of Fx's state into the bits used.
    (h.finish().wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 32) as u32
}

/// Slots for `n` states at a load of at most 7/8 (at least 16).
fn bits_for(n: usize) -> u32 {
    let need = (n + n / 7 + 1).max(16);
    need.next_power_of_two().trailing_zeros()
}

impl Registry {
    /// An empty registry for states of `words` words.
    pub fn new(words: usize) -> Self {
        let bits = bits_for(0);
        Registry {
            words,
            arena: Vec::new(),
            slots: vec![(0, 0); 1 << bits],
            bits,
            len: 0,
        }
    }

    /// Number of states.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether no state was inserted.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The state with this id.
    pub fn get(&self, id: StateId) -> &[u64] {
        let w = self.words;
        &self.arena[id as usize * w..(id as usize + 1) * w]
    }

    #[inline]
    fn home(&self, h: u32) -> usize {
        (h as usize) >> (32 - self.bits)
    }

    /// Inserts `state` unless present; returns its id and whether it is new.
    ///
    /// Panics if more than `u32::MAX - 1` states are inserted (callers bound the count).
    pub fn insert(&mut self, state: &[u64]) -> (StateId, bool) {
        debug_assert_eq!(state.len(), self.words);
        if (self.len + 1) * 8 > self.slots.len() * 7 {
            self.grow();
        }
        let h = hash(state);
        let mask = self.slots.len() - 1;
        let w = self.words;
        let mut i = self.home(h);
        loop {
            let (sh, sid) = self.slots[i];
            if sid == 0 {
                let id = StateId::try_from(self.len).expect("fewer than 2^32 - 1 states");
                self.slots[i] = (h, id + 1);
                self.arena.extend_from_slice(state);
                self.len += 1;
                return (id, true);
            }
            let id = sid - 1;
            if sh == h && &self.arena[id as usize * w..(id as usize + 1) * w] == state {
                return (id, false);
            }
            i = (i + 1) & mask;
        }
    }

    fn grow(&mut self) {
        self.resize(self.bits + 1);
    }

    /// Moves every (hash, id) pair into a table of `2^bits` slots.
    fn resize(&mut self, bits: u32) {
        assert!(bits <= 32, "a registry holds at most 2^32 - 1 states");
        let old = std::mem::replace(&mut self.slots, vec![(0, 0); 1 << bits]);
        self.bits = bits;
        let mask = self.slots.len() - 1;
        for (h, sid) in old {
            if sid != 0 {
                let mut i = self.home(h);
                while self.slots[i].1 != 0 {
                    i = (i + 1) & mask;
                }
                self.slots[i] = (h, sid);
            }
        }
    }

    /// Forgets every state (keeps the allocations unless they are far larger than the last
    /// use needed: a search that clears often must not pay for its largest use each time).
    pub fn clear(&mut self) {
        let bits = bits_for(self.len);
        if self.bits > bits + 2 {
            self.slots = vec![(0, 0); 1 << (bits + 1)];
            self.bits = bits + 1;
        } else {
            self.slots.fill((0, 0));
        }
        self.arena.clear();
        self.len = 0;
    }
}
