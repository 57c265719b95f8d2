//! Paige–Tarjan three-way partition refinement for labelled graphs, O(m log n).
//!
//! Blocks are kept stable with respect to every *superblock* (a union of blocks). While some
//! superblock `S` holds two or more blocks, the smaller `B` of two of its blocks (so
//! `|B| <= |S|/2`) becomes a superblock of its own and, for each label `a`, every block is split
//! by "has an `a`-edge into `B`" and then by "has no `a`-edge into `S \ B`". The second split
//! scans only `B`'s in-edges: each edge points to a counter of the `a`-edges from its source
//! into its target's superblock, and a source has no `a`-edge into `S \ B` exactly when its
//! count into `B` equals its count into `S`. A node is in the smaller half O(log n) times, and
//! each time its in-edges are scanned once.

use crate::partition::RefinablePartition;
use crate::stop::{never, Stopped, Throttle};

const NONE: u32 = u32::MAX;

/// The coarsest stable refinement of `initial` (class keys per node): the coarsest
/// bisimulation that never merges nodes of different initial classes. Returns the class of
/// each node (numbered by first node) and the number of classes. Edges must be in range.
pub fn coarsest_stable(
    n: usize,
    num_labels: usize,
    edges: &[(u32, u32, u32)],
    initial: &[u32],
) -> (Vec<u32>, usize) {
    coarsest_stable_within(n, num_labels, edges, initial, &never)
        .unwrap_or_else(|Stopped| unreachable!("never stops"))
}

/// [`coarsest_stable`] that calls `stop` every few thousand steps and gives up with
/// [`Stopped`] once it returns true.
pub fn coarsest_stable_within(
    n: usize,
    num_labels: usize,
    edges: &[(u32, u32, u32)],
    initial: &[u32],
    stop: &dyn Fn() -> bool,
) -> Result<(Vec<u32>, usize), Stopped> {
    let mut r = Refiner::new(n, num_labels, edges, initial);
    r.run(&mut Throttle::new(stop))?;
    Ok(r.part.canonical_classes())
}

struct Refiner {
    part: RefinablePartition,
    // In-edges grouped by target: for slot i, source, label and counter of `(source, label,
    // superblock of target)`.
    in_off: Vec<u32>,
    in_src: Vec<u32>,
    in_lab: Vec<u32>,
    in_cnt: Vec<u32>,
    counts: Vec<u32>,
    free: Vec<u32>,
    // Superblocks: their blocks, and each block's superblock and position in that list.
    block_sb: Vec<u32>,
    block_pos: Vec<u32>,
    sb_blocks: Vec<Vec<u32>>,
    in_queue: Vec<bool>,
    queue: Vec<u32>,
    // Scratch.
    splits: Vec<(u32, u32)>,
    by_label: Vec<Vec<u32>>,
    // Labels of srcs_by_label kept for the initial split.
    srcs_by_label: Vec<Vec<u32>>,
}

impl Refiner {
    fn new(n: usize, num_labels: usize, edges: &[(u32, u32, u32)], initial: &[u32]) -> Self {
        let m = edges.len();
        // In-edge CSR.
        let mut in_off = vec![0u32; n + 1];
        for &(_, _, t) in edges {
            in_off[t as usize + 1] += 1;
        }
        for i in 0..n {
            in_off[i + 1] += in_off[i];
        }
        let mut fill = in_off.clone();
        let mut in_src = vec![0u32; m];
        let mut in_lab = vec![0u32; m];
        let mut slot_of = vec![0u32; m];
        for (e, &(s, l, t)) in edges.iter().enumerate() {
            let p = fill[t as usize];
            fill[t as usize] += 1;
            in_src[p as usize] = s;
            in_lab[p as usize] = l;
            slot_of[e] = p;
        }
        // Edges grouped by source, to give each (source, label) pair its counter into the
        // initial superblock (all nodes).
        let mut out_off = vec![0u32; n + 1];
        for &(s, _, _) in edges {
            out_off[s as usize + 1] += 1;
        }
        for i in 0..n {
            out_off[i + 1] += out_off[i];
        }
        let mut out_edges = vec![0u32; m];
        for (e, &(s, _, _)) in edges.iter().enumerate() {
            let p = &mut out_off[s as usize];
            out_edges[*p as usize] = e as u32;
            *p += 1;
        }
        // out_off[s] now holds the end of s's range; s's range starts at out_off[s-1].
        let mut in_cnt = vec![0u32; m];
        let mut counts: Vec<u32> = Vec::new();
        let mut stamp = vec![NONE; num_labels];
        let mut cid = vec![0u32; num_labels];
        let mut srcs_by_label = vec![Vec::new(); num_labels];
        let mut start = 0usize;
        for (s, &stop) in out_off[..n].iter().enumerate() {
            let stop = stop as usize;
            for &e in &out_edges[start..stop] {
                let l = edges[e as usize].1 as usize;
                if stamp[l] != s as u32 {
                    stamp[l] = s as u32;
                    cid[l] = counts.len() as u32;
                    counts.push(0);
                    srcs_by_label[l].push(s as u32);
                }
                counts[cid[l] as usize] += 1;
                in_cnt[slot_of[e as usize] as usize] = cid[l];
            }
            start = stop;
        }
        drop(out_edges);
        drop(slot_of);

        let part = RefinablePartition::from_classes(initial);
        let blocks = part.set_count();
        Refiner {
            part,
            in_off,
            in_src,
            in_lab,
            in_cnt,
            counts,
            free: Vec::new(),
            block_sb: vec![0; blocks],
            block_pos: (0..blocks as u32).collect(),
            sb_blocks: vec![(0..blocks as u32).collect()],
            in_queue: vec![false],
            queue: Vec::new(),
            splits: Vec::new(),
            by_label: vec![Vec::new(); num_labels],
            srcs_by_label,
        }
    }

    /// Splits blocks by the current marks and files new blocks under their parent's superblock.
    fn split(&mut self) {
        self.part.split(&mut self.splits);
        for (old, new) in self.splits.drain(..) {
            let sb = self.block_sb[old as usize];
            debug_assert_eq!(new as usize, self.block_sb.len());
            self.block_sb.push(sb);
            self.block_pos
                .push(self.sb_blocks[sb as usize].len() as u32);
            self.sb_blocks[sb as usize].push(new);
            if !self.in_queue[sb as usize] && self.sb_blocks[sb as usize].len() >= 2 {
                self.in_queue[sb as usize] = true;
                self.queue.push(sb);
            }
        }
    }

    fn alloc_counter(&mut self) -> u32 {
        match self.free.pop() {
            Some(c) => c,
            None => {
                self.counts.push(0);
                (self.counts.len() - 1) as u32
            }
        }
    }

    fn run(&mut self, throttle: &mut Throttle) -> Result<(), Stopped> {
        if self.sb_blocks[0].len() >= 2 {
            self.in_queue[0] = true;
            self.queue.push(0);
        }
        // Stability with respect to the initial superblock: split by "has an a-edge".
        for l in 0..self.srcs_by_label.len() {
            let srcs = std::mem::take(&mut self.srcs_by_label[l]);
            for &s in &srcs {
                self.part.mark(s);
            }
            self.split();
        }
        self.srcs_by_label = Vec::new();

        let n = self.in_off.len() - 1;
        let mut cnt_b = vec![NONE; n]; // count(s, a, B)
        let mut cnt_s = vec![NONE; n]; // count(s, a, S ∪ B)
        let mut touched: Vec<u32> = Vec::new();
        let mut labels_hit: Vec<u32> = Vec::new();
        let mut splitter: Vec<u32> = Vec::new();

        while let Some(&sb) = self.queue.last() {
            throttle.work(1)?;
            let blocks = &self.sb_blocks[sb as usize];
            if blocks.len() < 2 {
                self.queue.pop();
                self.in_queue[sb as usize] = false;
                continue;
            }
            // The smaller of two blocks has at most half the superblock's nodes.
            let (b1, b2) = (blocks[0], blocks[1]);
            let b = if self.part.size(b1) <= self.part.size(b2) {
                b1
            } else {
                b2
            };
            self.detach_block(sb, b);
            if self.sb_blocks[sb as usize].len() < 2 {
                self.queue.pop();
                self.in_queue[sb as usize] = false;
            }
            let new_sb = self.sb_blocks.len() as u32;
            self.sb_blocks.push(vec![b]);
            self.in_queue.push(false);
            self.block_sb[b as usize] = new_sb;
            self.block_pos[b as usize] = 0;

            // In-edges of B, bucketed by label (B may split below, so copy it first).
            splitter.clear();
            splitter.extend_from_slice(self.part.elements(b));
            for &u in &splitter {
                let (lo, hi) = (self.in_off[u as usize], self.in_off[u as usize + 1]);
                throttle.work(1 + (hi - lo) as usize)?;
                for slot in lo..hi {
                    let l = self.in_lab[slot as usize];
                    let bucket = &mut self.by_label[l as usize];
                    if bucket.is_empty() {
                        labels_hit.push(l);
                    }
                    bucket.push(slot);
                }
            }
            for &l in &labels_hit {
                let slots = std::mem::take(&mut self.by_label[l as usize]);
                for &slot in &slots {
                    let s = self.in_src[slot as usize] as usize;
                    if cnt_b[s] == NONE {
                        cnt_b[s] = self.alloc_counter();
                        cnt_s[s] = self.in_cnt[slot as usize];
                        touched.push(s as u32);
                    }
                    self.counts[cnt_b[s] as usize] += 1;
                }
                // Split by "has an l-edge into B".
                for &s in &touched {
                    self.part.mark(s);
                }
                self.split();
                // Split by "has no l-edge into S \ B".
                for &s in &touched {
                    let s = s as usize;
                    if self.counts[cnt_b[s] as usize] == self.counts[cnt_s[s] as usize] {
                        self.part.mark(s as u32);
                    }
                }
                self.split();
                // Edges into B now count towards their own superblock.
                for &slot in &slots {
                    let s = self.in_src[slot as usize] as usize;
                    let old = self.in_cnt[slot as usize] as usize;
                    self.counts[old] -= 1;
                    if self.counts[old] == 0 {
                        self.free.push(old as u32);
                    }
                    self.in_cnt[slot as usize] = cnt_b[s];
                }
                for &s in &touched {
                    cnt_b[s as usize] = NONE;
                }
                touched.clear();
                let mut slots = slots;
                slots.clear();
                self.by_label[l as usize] = slots;
            }
            labels_hit.clear();
        }
        Ok(())
    }

    /// Removes block `b` from superblock `sb`'s list in O(1).
    fn detach_block(&mut self, sb: u32, b: u32) {
        let list = &mut self.sb_blocks[sb as usize];
        let pos = self.block_pos[b as usize] as usize;
        list.swap_remove(pos);
        if pos < list.len() {
            let moved = list[pos];
            self.block_pos[moved as usize] = pos as u32;
        }
    }
}
