//! A refinable partition of `0..n` with O(1) marking and splitting in time proportional to
//! the marked elements: the data structure partition-refinement algorithms are built on.
//!
//! Elements are stored in one permutation array so that every set is a contiguous range;
//! the marked elements of a set occupy the front of its range. Splits can be undone in the
//! reverse order they were made ([`RefinablePartition::merge_last`]), which is how a
//! backtracking search returns to an earlier partition without keeping copies of it.

pub(crate) struct RefinablePartition {
    elems: Vec<u32>,
    loc: Vec<u32>,
    set_of: Vec<u32>,
    first: Vec<u32>,
    mid: Vec<u32>,
    end: Vec<u32>,
    touched: Vec<u32>,
}

impl RefinablePartition {
    /// A partition of `0..n` into the classes given by `initial` (any `u32` class keys), with
    /// sets numbered by first occurrence. `n == 0` gives the empty partition.
    pub fn from_classes(initial: &[u32]) -> Self {
        let n = initial.len();
        let (keys, sets) = crate::bisim::signature::canonical(initial);
        let mut count = vec![0u32; sets + 1];
        for &k in &keys {
            count[k as usize + 1] += 1;
        }
        for i in 0..sets {
            count[i + 1] += count[i];
        }
        let first: Vec<u32> = count[..sets].to_vec();
        let end: Vec<u32> = count[1..].to_vec();
        let mut fill = first.clone();
        let mut elems = vec![0u32; n];
        let mut loc = vec![0u32; n];
        for (e, &k) in keys.iter().enumerate() {
            let p = fill[k as usize];
            elems[p as usize] = e as u32;
            loc[e] = p;
            fill[k as usize] += 1;
        }
        RefinablePartition {
            elems,
            loc,
            set_of: keys,
            mid: first.clone(),
            first,
            end,
            touched: Vec::new(),
        }
    }

    pub fn set_count(&self) -> usize {
        self.first.len()
    }

    pub fn size(&self, s: u32) -> usize {
        (self.end[s as usize] - self.first[s as usize]) as usize
    }

    pub fn elements(&self, s: u32) -> &[u32] {
        &self.elems[self.first[s as usize] as usize..self.end[s as usize] as usize]
    }

    /// The set holding `e`.
    pub fn set_of(&self, e: u32) -> u32 {
        self.set_of[e as usize]
    }

    /// Undoes the split that created `new` (the last set created) out of `old`, as reported
    /// by [`RefinablePartition::split`]; splits made after it must have been undone first.
    /// No element may be marked. The merged set keeps its elements, in some order.
    pub fn merge_last(&mut self, old: u32, new: u32) {
        let (o, n) = (old as usize, new as usize);
        debug_assert_eq!(n + 1, self.first.len(), "only the last split can be undone");
        debug_assert_eq!(self.end[n], self.first[o], "{new} was split off {old}");
        debug_assert!(self.touched.is_empty(), "no marks pending");
        let f = self.first[n];
        for &e in &self.elems[f as usize..self.end[n] as usize] {
            self.set_of[e as usize] = old;
        }
        self.first[o] = f;
        self.mid[o] = f;
        self.first.pop();
        self.mid.pop();
        self.end.pop();
    }

    /// Marks `e`; marking an element twice is harmless.
    pub fn mark(&mut self, e: u32) {
        let s = self.set_of[e as usize] as usize;
        let i = self.loc[e as usize];
        let m = self.mid[s];
        if i < m {
            return;
        }
        if m == self.first[s] {
            self.touched.push(s as u32);
        }
        let other = self.elems[m as usize];
        self.elems[m as usize] = e;
        self.elems[i as usize] = other;
        self.loc[e as usize] = m;
        self.loc[other as usize] = i;
        self.mid[s] = m + 1;
    }

    /// Splits every set that has marked and unmarked elements: the marked ones form a new set.
    /// Pushes `(old, new)` for each split onto `out`, and clears all marks.
    pub fn split(&mut self, out: &mut Vec<(u32, u32)>) {
        for t in std::mem::take(&mut self.touched) {
            let s = t as usize;
            let (f, m) = (self.first[s], self.mid[s]);
            if m == self.end[s] {
                self.mid[s] = f;
                continue;
            }
            let ns = self.first.len() as u32;
            self.first.push(f);
            self.mid.push(f);
            self.end.push(m);
            self.first[s] = m;
            self.mid[s] = m;
            for &e in &self.elems[f as usize..m as usize] {
                self.set_of[e as usize] = ns;
            }
            out.push((t, ns));
        }
    }

    /// Class of every element, numbered by the first element (in `0..n` order) of each class.
    pub fn canonical_classes(&self) -> (Vec<u32>, usize) {
        let mut remap = vec![u32::MAX; self.set_count()];
        let mut next = 0u32;
        let classes = self
            .set_of
            .iter()
            .map(|&s| {
                let r = &mut remap[s as usize];
                if *r == u32::MAX {
                    *r = next;
                    next += 1;
                }
                *r
            })
            .collect();
        (classes, next as usize)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn marks_and_splits() {
        let mut p = RefinablePartition::from_classes(&[7, 7, 3, 7, 3]);
        assert_eq!(p.set_count(), 2);
        assert_eq!(p.size(0), 3);
        p.mark(1);
        p.mark(1);
        p.mark(2);
        p.mark(4);
        let mut out = Vec::new();
        p.split(&mut out);
        // set 1 ({2,4}) was fully marked: unchanged; set 0 split off {1}.
        assert_eq!(out, vec![(0, 2)]);
        assert_eq!(p.elements(2), &[1]);
        let (c, k) = p.canonical_classes();
        assert_eq!(k, 3);
        assert_eq!(c, vec![0, 1, 2, 0, 2]);
        // Undo the split: back to the first partition.
        p.merge_last(0, 2);
        assert_eq!(p.set_count(), 2);
        assert_eq!((p.set_of(1), p.size(0)), (0, 3));
        assert_eq!(p.canonical_classes(), (vec![0, 0, 1, 0, 1], 2));
    }
}
