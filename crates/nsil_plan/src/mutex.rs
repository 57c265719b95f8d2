//! Pairs of facts that no reachable state holds together (h^2 mutexes, Haslum & Geffner 2000),
//! for the goal agenda ([`crate::agenda`]).
//!
//! The reachable pairs are computed as a fixpoint over the operators, as h^2 does: a pair
//! `{p, q}` is reachable if the initial state holds both, or if an operator whose
//! preconditions are pairwise reachable adds `p` and either adds `q` too or leaves `q` alone
//! (does not delete it) while `q` is reachable with each of its preconditions. Every pair
//! outside the fixpoint is a mutex. Rows are bit sets, so an operator's round is a few word
//! operations per fact it adds: blocksworld with 40 blocks (1,721 facts, 3,280 operators)
//! takes a few milliseconds.

use crate::limit::Limit;
use crate::task::{FactId, Task};

/// The pairs of facts a task's reachable states can hold together; the rest are mutexes.
pub struct Mutexes {
    words: usize,
    /// Row `p`: the facts reachable together with `p` (`p` itself when `p` is reachable).
    rows: Vec<u64>,
}

impl Mutexes {
    /// The reachable pairs of `task`, or `None` once `limit` expires.
    pub fn of(task: &Task, limit: &Limit) -> Option<Self> {
        let n = task.facts.len();
        let words = n.div_ceil(64).max(1);
        let mut m = Mutexes {
            words,
            rows: vec![0; n * words],
        };
        for &p in &task.init {
            for &q in &task.init {
                m.set(p, q);
            }
        }
        let mut with = vec![0u64; words];
        let mut changed = true;
        while changed {
            changed = false;
            if limit.expired() {
                return None;
            }
            for op in &task.ops {
                if !op.pre.iter().all(|&p| m.reachable(p)) {
                    continue;
                }
                // The facts reachable with every precondition (all reachable facts when
                // there are none); the operator applies only if the preconditions are
                // pairwise reachable.
                match op.pre.first() {
                    Some(&first) => with.copy_from_slice(m.row(first)),
                    None => {
                        with.iter_mut().for_each(|w| *w = 0);
                        for p in 0..n as FactId {
                            if m.reachable(p) {
                                with[(p >> 6) as usize] |= 1 << (p & 63);
                            }
                        }
                    }
                }
                for &p in op.pre.iter().skip(1) {
                    for (w, r) in with.iter_mut().zip(m.row(p)) {
                        *w &= r;
                    }
                }
                if !op
                    .pre
                    .iter()
                    .all(|&p| with[(p >> 6) as usize] >> (p & 63) & 1 == 1)
                {
                    continue;
                }
                for &d in &op.del {
                    with[(d >> 6) as usize] &= !(1 << (d & 63));
                }
                for &a in &op.add {
                    with[(a >> 6) as usize] |= 1 << (a & 63);
                }
                for &a in &op.add {
                    changed |= m.join(a, &with);
                }
            }
        }
        Some(m)
    }

    fn row(&self, p: FactId) -> &[u64] {
        let at = p as usize * self.words;
        &self.rows[at..at + self.words]
    }

    fn set(&mut self, p: FactId, q: FactId) {
        self.rows[p as usize * self.words + (q >> 6) as usize] |= 1 << (q & 63);
    }

    fn has(&self, p: FactId, q: FactId) -> bool {
        self.rows[p as usize * self.words + (q >> 6) as usize] >> (q & 63) & 1 == 1
    }

    /// Adds `{p, q}` for every `q` of `with` (both ways); whether anything was new.
    fn join(&mut self, p: FactId, with: &[u64]) -> bool {
        let mut changed = false;
        for (w, &x) in with.iter().enumerate() {
            let at = p as usize * self.words + w;
            let mut new = x & !self.rows[at];
            if new == 0 {
                continue;
            }
            changed = true;
            self.rows[at] |= new;
            while new != 0 {
                let q = (w * 64) as FactId + new.trailing_zeros();
                self.set(q, p);
                new &= new - 1;
            }
        }
        changed
    }

    /// Whether some reachable state holds `p`.
    pub fn reachable(&self, p: FactId) -> bool {
        self.has(p, p)
    }

    /// Whether `p` and `q` are both reachable but no reachable state holds them together.
    pub fn exclusive(&self, p: FactId, q: FactId) -> bool {
        self.reachable(p) && self.reachable(q) && !self.has(p, q)
    }
}
