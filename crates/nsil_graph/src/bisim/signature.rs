//! Signature refinement: split every block by its nodes' sets of `(label, successor block)`
//! until the partition is stable.
//!
//! One round is a sequential pass over the out-edges plus a hash-grouping of the nodes, so it
//! is cache-friendly where Paige–Tarjan jumps around memory; but a graph can need up to n rounds
//! (a chain needs one per node). [`refine_rounds`] therefore gives up when a round adds fewer
//! than one block per [`MIN_GROWTH`] existing blocks, or after [`MAX_ROUNDS`], leaving a partition
//! that is still coarser than the bisimulation for Paige–Tarjan to finish.

use rustc_hash::FxHashMap;

use super::out_edges::OutEdges;
use crate::stop::Stopped;

/// Stop after this many rounds without reaching stability.
pub const MAX_ROUNDS: usize = 24;

/// Stop when a round multiplies the number of blocks by less than `1 + 1/MIN_GROWTH`.
pub const MIN_GROWTH: usize = 8;

/// Graphs with at least this many edges build signatures on several threads.
const PARALLEL_EDGES: usize = 500_000;

/// At most this many threads build signatures.
const MAX_THREADS: usize = 8;

/// Writes each node's signature, the sorted distinct `(label << 32) | block of target`, into
/// `sig[off[v]..end[v]]`, splitting the nodes into `threads` contiguous chunks.
fn signatures(
    off: &[u32],
    out: &[(u32, u32, u32)],
    class_of: &[u32],
    sig: &mut [u64],
    end: &mut [u32],
    threads: usize,
) {
    let n = end.len();
    if threads <= 1 || n < 2 {
        signature_range(0, off, out, class_of, sig, end);
        return;
    }
    // Chunks of about equal edge counts.
    let m = out.len();
    let mut cuts = vec![0usize];
    for t in 1..threads {
        let target = (m * t / threads) as u32;
        let v = off.partition_point(|&o| o < target).min(n);
        cuts.push(v.max(*cuts.last().unwrap()));
    }
    cuts.push(n);
    std::thread::scope(|scope| {
        let mut sig_rest = sig;
        let mut end_rest = end;
        let mut consumed_edges = 0usize;
        for w in cuts.windows(2) {
            let (lo, hi) = (w[0], w[1]);
            let edges_here = off[hi] as usize - consumed_edges;
            let (sig_chunk, s_rest) = std::mem::take(&mut sig_rest).split_at_mut(edges_here);
            let (end_chunk, e_rest) = std::mem::take(&mut end_rest).split_at_mut(hi - lo);
            sig_rest = s_rest;
            end_rest = e_rest;
            let base = consumed_edges;
            consumed_edges += edges_here;
            scope.spawn(move || {
                signature_range_offset(lo, base, off, out, class_of, sig_chunk, end_chunk)
            });
        }
    });
}

fn signature_range(
    first: usize,
    off: &[u32],
    out: &[(u32, u32, u32)],
    class_of: &[u32],
    sig: &mut [u64],
    end: &mut [u32],
) {
    signature_range_offset(first, 0, off, out, class_of, sig, end)
}

/// Signatures of nodes `first..first + end.len()`, whose edges start at global edge `base`
/// (the start of `sig`).
fn signature_range_offset(
    first: usize,
    base: usize,
    off: &[u32],
    out: &[(u32, u32, u32)],
    class_of: &[u32],
    sig: &mut [u64],
    end: &mut [u32],
) {
    for (i, e) in end.iter_mut().enumerate() {
        let v = first + i;
        let (lo, hi) = (off[v] as usize, off[v + 1] as usize);
        let s = &mut sig[lo - base..hi - base];
        for (slot, &(l, t, _)) in s.iter_mut().zip(&out[lo..hi]) {
            *slot = (u64::from(l) << 32) | u64::from(class_of[t as usize]);
        }
        s.sort_unstable();
        let mut w = 0;
        for r in 0..s.len() {
            if r == 0 || s[r] != s[w - 1] {
                s[w] = s[r];
                w += 1;
            }
        }
        *e = (lo + w) as u32;
    }
}

/// Dense class ids for any class keys, numbered by first node, and their number.
pub fn canonical<K: std::hash::Hash + Eq + Copy>(keys: &[K]) -> (Vec<u32>, usize) {
    let mut map: FxHashMap<K, u32> = FxHashMap::default();
    let classes = keys
        .iter()
        .map(|&k| {
            let next = map.len() as u32;
            *map.entry(k).or_insert(next)
        })
        .collect();
    (classes, map.len())
}

/// Refines `class_of` (with `k` classes, numbered by first node) in place by signature rounds.
/// Returns `true` when the partition is stable (it is then the coarsest bisimulation refining
/// the input), `false` when the rounds stopped early. Either way `class_of` never separates
/// bisimilar nodes and stays numbered by first node. `stop` is asked before every round
/// (one costs O(m)); `Err(Stopped)` when it says to stop.
pub fn refine_rounds(
    n: usize,
    num_labels: usize,
    out: &OutEdges,
    class_of: &mut Vec<u32>,
    k: &mut usize,
    stop: &dyn Fn() -> bool,
) -> Result<bool, Stopped> {
    if *k == n {
        return Ok(true);
    }
    if *k == 1 && num_labels <= 64 {
        // From one block, the first round splits by the set of out-labels: a bit mask.
        let mask: Vec<u64> = (0..n)
            .map(|v| out.of(v).iter().fold(0u64, |m, &(l, _, _)| m | (1 << l)))
            .collect();
        let (classes, k_new) = canonical(&mask);
        *class_of = classes;
        let grown = k_new - *k;
        *k = k_new;
        if grown == 0 || k_new == n {
            return Ok(true);
        }
    }
    let off = out.offsets();
    let rows = out.rows();
    let m = rows.len();
    let mut sig = vec![0u64; m];
    let mut end = vec![0u32; n];
    let mut next = vec![0u32; n];
    let threads = if m >= PARALLEL_EDGES {
        std::thread::available_parallelism().map_or(1, |p| p.get().min(MAX_THREADS))
    } else {
        1
    };
    for _ in 0..MAX_ROUNDS {
        if stop() {
            return Err(Stopped);
        }
        signatures(off, rows, class_of, &mut sig, &mut end, threads);
        let mut groups: FxHashMap<(u32, &[u64]), u32> = FxHashMap::default();
        groups.reserve(n);
        for v in 0..n {
            let key = (class_of[v], &sig[off[v] as usize..end[v] as usize]);
            let fresh = groups.len() as u32;
            next[v] = *groups.entry(key).or_insert(fresh);
        }
        let k_new = groups.len();
        drop(groups);
        std::mem::swap(class_of, &mut next);
        let grown = k_new - *k;
        *k = k_new;
        if grown == 0 || k_new == n {
            return Ok(true);
        }
        if grown * MIN_GROWTH < k_new - grown {
            return Ok(false);
        }
    }
    Ok(false)
}
