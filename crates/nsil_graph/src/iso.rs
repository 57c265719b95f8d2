//! Isomorphism of labelled multigraphs by colour refinement and individualisation.
//!
//! Labels are compared by name; parallel edges count (a pair of nodes joined by two `MOVE`
//! edges only matches a pair joined by two `MOVE` edges). Nodes of the two graphs are coloured
//! jointly, as one disjoint union, by 1-dimensional Weisfeiler–Leman refinement over labelled
//! in- and out-edges, which any isomorphism must preserve; every colour class must hold as
//! many nodes of one graph as of the other. When colours alone do not pin the mapping down,
//! the first node of `a` whose class is not yet a pair is individualised against each
//! candidate of its class in `b` and refinement repeats (depth-first, with an explicit stack;
//! backtracking undoes the splits made since, rather than keeping copies of colourings). A
//! complete colour match is checked edge by edge before it is returned, so the answer is
//! always exact.
//!
//! Refinement is Hopcroft's: a class is split by the number of `l`-edges its nodes have into
//! or out of a *splitter* class, and when a class splits, only the smaller part becomes a
//! splitter (unless the class was still waiting to be one), so a node is in a splitter
//! O(log n) times and a whole refinement costs O((n + m) log n). On a 100,000-node cycle,
//! where individualising one node pins every other one by its distance from it, matching
//! takes well under a second (recomputing every colour each round took minutes: the
//! distance classes grow by one per round). Highly regular graphs that are *not* isomorphic
//! (a long cycle against two cycles of half its length) defeat refinement: every candidate
//! of the first individualisation must be tried and refuted, which is quadratic in the
//! number of nodes here and exponential in general for every known algorithm. Give such
//! searches a limit through [`isomorphism_within`].
//!
//! ```
//! use nsil_graph::{LabelledGraph, iso};
//! let mut a = LabelledGraph::new();
//! let mut b = LabelledGraph::new();
//! for id in ["x", "y"] { a.add_node(id).unwrap(); }
//! for id in ["p", "q"] { b.add_node(id).unwrap(); }
//! a.add_edge_by_id("x", "y", "MOVE").unwrap();
//! b.add_edge_by_id("q", "p", "MOVE").unwrap();
//! let map = iso::isomorphism(&a, &b).unwrap();
//! assert_eq!(b.node(map[0]).id, "q");
//! ```

use petgraph::graph::NodeIndex;

use crate::graph::LabelledGraph;
use crate::partition::RefinablePartition;
use crate::stop::{never, Stopped, Throttle};

/// Whether `a` and `b` are isomorphic as labelled multigraphs.
pub fn isomorphic(a: &LabelledGraph, b: &LabelledGraph) -> bool {
    isomorphism(a, b).is_some()
}

/// An isomorphism from `a` to `b`, as the image in `b` of each node of `a` (by index), if any.
pub fn isomorphism(a: &LabelledGraph, b: &LabelledGraph) -> Option<Vec<NodeIndex>> {
    isomorphism_within(a, b, &never).unwrap_or_else(|Stopped| unreachable!("never stops"))
}

/// [`isomorphism`] that calls `stop` every few thousand steps and gives up with
/// [`Stopped`] once it returns true.
pub fn isomorphism_within(
    a: &LabelledGraph,
    b: &LabelledGraph,
    stop: &dyn Fn() -> bool,
) -> Result<Option<Vec<NodeIndex>>, Stopped> {
    let n = a.node_count();
    if n != b.node_count() || a.edge_count() != b.edge_count() {
        return Ok(None);
    }
    let (la, lb, labels) = crate::graph::unify_labels(a, b);
    let ta: Vec<(u32, u32, u32)> = a
        .triples()
        .into_iter()
        .map(|(s, l, t)| (s, la[l as usize], t))
        .collect();
    let tb: Vec<(u32, u32, u32)> = b
        .triples()
        .into_iter()
        .map(|(s, l, t)| (s, lb[l as usize], t))
        .collect();
    let histogram = |t: &[(u32, u32, u32)]| {
        let mut h = vec![0usize; labels];
        for &(_, l, _) in t {
            h[l as usize] += 1;
        }
        h
    };
    if histogram(&ta) != histogram(&tb) {
        return Ok(None);
    }
    let union = Union::new(n, labels, &ta, &tb);
    let Some(map) = Search::new(&union, stop).run()? else {
        return Ok(None);
    };
    let mut mapped: Vec<(u32, u32, u32)> = ta
        .iter()
        .map(|&(s, l, t)| (map[s as usize], l, map[t as usize]))
        .collect();
    mapped.sort_unstable();
    let mut expected = tb;
    expected.sort_unstable();
    // Refinement guarantees this; the check keeps the answer exact whatever happens.
    Ok((mapped == expected).then(|| {
        map.into_iter()
            .map(|v| NodeIndex::new(v as usize))
            .collect()
    }))
}

/// An edge `(source, label, target)`.
type Triple = (u32, u32, u32);

/// The disjoint union of the two graphs: nodes `0..n` are `a`'s, `n..2n` are `b`'s. Edges
/// are kept in both directions, grouped by node: `(label, other end)`.
struct Union {
    n: usize,
    labels: usize,
    out_off: Vec<u32>,
    out: Vec<(u32, u32)>,
    in_off: Vec<u32>,
    inc: Vec<(u32, u32)>,
}

impl Union {
    fn new(n: usize, labels: usize, ta: &[(u32, u32, u32)], tb: &[(u32, u32, u32)]) -> Self {
        let shift = n as u32;
        let edges: Vec<(u32, u32, u32)> = ta
            .iter()
            .copied()
            .chain(tb.iter().map(|&(s, l, t)| (s + shift, l, t + shift)))
            .collect();
        let group = |key: fn(&Triple) -> Triple| {
            let mut off = vec![0u32; 2 * n + 1];
            for e in &edges {
                off[key(e).0 as usize + 1] += 1;
            }
            for v in 0..2 * n {
                off[v + 1] += off[v];
            }
            let mut fill = off.clone();
            let mut items = vec![(0u32, 0u32); edges.len()];
            for e in &edges {
                let (v, l, w) = key(e);
                items[fill[v as usize] as usize] = (l, w);
                fill[v as usize] += 1;
            }
            (off, items)
        };
        let (out_off, out) = group(|&(s, l, t)| (s, l, t));
        let (in_off, inc) = group(|&(s, l, t)| (t, l, s));
        Union {
            n,
            labels,
            out_off,
            out,
            in_off,
            inc,
        }
    }

    fn out(&self, v: u32) -> &[(u32, u32)] {
        &self.out[self.out_off[v as usize] as usize..self.out_off[v as usize + 1] as usize]
    }

    fn inc(&self, v: u32) -> &[(u32, u32)] {
        &self.inc[self.in_off[v as usize] as usize..self.in_off[v as usize + 1] as usize]
    }
}

/// A choice point: `a`'s node `x` was matched with `b`'s node `y` when the partition had its
/// first `undo_mark` splits (undo back to them to try the next candidate).
struct Frame {
    x: u32,
    y: u32,
    undo_mark: usize,
    first_open: u32,
}

/// The colouring of the union, its refinement and the backtracking over individualisations.
struct Search<'a> {
    g: &'a Union,
    part: RefinablePartition,
    /// Every split made, `(old, new)`, in order: undone in reverse to backtrack.
    splits: Vec<(u32, u32)>,
    queue: Vec<u32>,
    in_queue: Vec<bool>,
    // Refinement scratch.
    count: Vec<u32>,
    touched: Vec<u32>,
    by_key: Vec<Vec<u32>>,
    keys_hit: Vec<u32>,
    splitter: Vec<u32>,
    fresh: Vec<(u32, u32)>,
    throttle: Throttle<'a>,
}

impl<'a> Search<'a> {
    fn new(g: &'a Union, stop: &'a dyn Fn() -> bool) -> Self {
        let total = 2 * g.n;
        Search {
            g,
            part: RefinablePartition::from_classes(&vec![0u32; total]),
            splits: Vec::new(),
            queue: Vec::new(),
            in_queue: Vec::new(),
            count: vec![0; total],
            touched: Vec::new(),
            by_key: vec![Vec::new(); 2 * g.labels],
            keys_hit: Vec::new(),
            splitter: Vec::new(),
            fresh: Vec::new(),
            throttle: Throttle::new(stop),
        }
    }

    /// The image in `b` (as `0..n`) of each node of `a`, or `None` when no isomorphism exists.
    fn run(mut self) -> Result<Option<Vec<u32>>, Stopped> {
        let n = self.g.n as u32;
        if n == 0 {
            return Ok(Some(Vec::new()));
        }
        self.in_queue.resize(self.part.set_count(), false);
        self.enqueue(0);
        let mut stack: Vec<Frame> = Vec::new();
        let mut first_open = 0u32;
        let mut ok = self.refine()?;
        loop {
            self.throttle.work(Throttle::STRIDE)?; // every step costs at least a refinement
            if ok {
                // Nodes of `a` before `first_open` are in classes of one node per graph.
                while first_open < n && self.part.size(self.part.set_of(first_open)) == 2 {
                    first_open += 1;
                }
                if first_open == n {
                    return Ok(Some(self.mapping()));
                }
                let x = first_open;
                let y = self
                    .next_candidate(x, None)
                    .expect("a balanced class holds a node of b");
                stack.push(Frame {
                    x,
                    y,
                    undo_mark: self.splits.len(),
                    first_open,
                });
                ok = self.individualise(x, y)?;
                continue;
            }
            // Backtrack: the next candidate of the deepest choice point with one left.
            loop {
                let Some(frame) = stack.last_mut() else {
                    return Ok(None);
                };
                let (x, last, mark) = (frame.x, frame.y, frame.undo_mark);
                first_open = frame.first_open;
                self.undo(mark);
                match self.next_candidate(x, Some(last)) {
                    Some(y) => {
                        stack.last_mut().expect("present").y = y;
                        ok = self.individualise(x, y)?;
                        break;
                    }
                    None => {
                        stack.pop();
                    }
                }
            }
        }
    }

    /// The smallest node of `b` after `after` in `x`'s class.
    fn next_candidate(&self, x: u32, after: Option<u32>) -> Option<u32> {
        let n = self.g.n as u32;
        self.part
            .elements(self.part.set_of(x))
            .iter()
            .copied()
            .filter(|&v| v >= n && after.is_none_or(|a| v > a))
            .min()
    }

    /// Gives `x` (of `a`) and `y` (of `b`, same class) a class of their own, then refines.
    fn individualise(&mut self, x: u32, y: u32) -> Result<bool, Stopped> {
        self.part.mark(x);
        self.part.mark(y);
        self.fresh.clear();
        self.part.split(&mut self.fresh);
        let fresh = std::mem::take(&mut self.fresh);
        let mut ok = true;
        for &(old, new) in &fresh {
            ok &= self.record_split(old, new);
        }
        self.fresh = fresh;
        if ok {
            self.refine()
        } else {
            self.reset_queue();
            Ok(false)
        }
    }

    /// Image of each node of `a` once every class is one node of each graph.
    fn mapping(&self) -> Vec<u32> {
        let n = self.g.n as u32;
        (0..n)
            .map(|x| {
                let cell = self.part.elements(self.part.set_of(x));
                let y = if cell[0] == x { cell[1] } else { cell[0] };
                y - n
            })
            .collect()
    }

    fn undo(&mut self, mark: usize) {
        while self.splits.len() > mark {
            let (old, new) = self.splits.pop().expect("non-empty");
            self.part.merge_last(old, new);
        }
        self.in_queue.truncate(self.part.set_count());
    }

    fn enqueue(&mut self, s: u32) {
        if !self.in_queue[s as usize] {
            self.in_queue[s as usize] = true;
            self.queue.push(s);
        }
    }

    fn reset_queue(&mut self) {
        for s in self.queue.drain(..) {
            self.in_queue[s as usize] = false;
        }
    }

    /// Logs the split of `new` off `old` and schedules splitters (Hopcroft: the smaller part,
    /// or both when `old` was still waiting). False when `new` does not hold as many nodes
    /// of `a` as of `b` (then `old` does not either, and no isomorphism respects the colours).
    fn record_split(&mut self, old: u32, new: u32) -> bool {
        self.splits.push((old, new));
        self.in_queue.resize(self.part.set_count(), false);
        if self.in_queue[old as usize] || self.part.size(new) <= self.part.size(old) {
            self.enqueue(new);
        } else {
            self.enqueue(old);
        }
        let n = self.g.n as u32;
        let members = self.part.elements(new);
        2 * members.iter().filter(|&&v| v < n).count() == members.len()
    }

    /// Refines to the coarsest equitable partition finer than the current one, splitting by
    /// the queued splitters. False when some class becomes unbalanced.
    fn refine(&mut self) -> Result<bool, Stopped> {
        while let Some(s) = self.queue.pop() {
            self.in_queue[s as usize] = false;
            // The splitter's members now: it may split while its edges are processed.
            let mut splitter = std::mem::take(&mut self.splitter);
            splitter.clear();
            splitter.extend_from_slice(self.part.elements(s));
            // Key 2l: the node has an l-edge into the splitter; 2l + 1: an l-edge from it.
            for &u in &splitter {
                let (inc, out) = (self.g.inc(u), self.g.out(u));
                self.throttle.work(1 + inc.len() + out.len())?;
                let keyed = inc
                    .iter()
                    .map(|&(l, v)| (2 * l, v))
                    .chain(out.iter().map(|&(l, v)| (2 * l + 1, v)));
                for (key, v) in keyed {
                    let bucket = &mut self.by_key[key as usize];
                    if bucket.is_empty() {
                        self.keys_hit.push(key);
                    }
                    bucket.push(v);
                }
            }
            self.splitter = splitter;
            let mut keys = std::mem::take(&mut self.keys_hit);
            let mut ok = true;
            for &key in &keys {
                let hits = std::mem::take(&mut self.by_key[key as usize]);
                if ok {
                    ok = self.split_by_counts(&hits);
                }
                let mut hits = hits;
                hits.clear();
                self.by_key[key as usize] = hits;
            }
            keys.clear();
            self.keys_hit = keys;
            if !ok {
                self.reset_queue();
                return Ok(false);
            }
        }
        Ok(true)
    }

    /// Splits every class by how many times each member occurs in `hits` (one entry per
    /// edge into or out of the splitter with one key). False on an unbalanced class.
    fn split_by_counts(&mut self, hits: &[u32]) -> bool {
        for &v in hits {
            if self.count[v as usize] == 0 {
                self.touched.push(v);
            }
            self.count[v as usize] += 1;
        }
        let mut touched = std::mem::take(&mut self.touched);
        let count = &self.count;
        touched.sort_unstable_by_key(|&v| (count[v as usize], v));
        let mut ok = true;
        let mut i = 0;
        while i < touched.len() && ok {
            let c = self.count[touched[i] as usize];
            let mut j = i;
            while j < touched.len() && self.count[touched[j] as usize] == c {
                self.part.mark(touched[j]);
                j += 1;
            }
            self.fresh.clear();
            self.part.split(&mut self.fresh);
            let fresh = std::mem::take(&mut self.fresh);
            for &(old, new) in &fresh {
                ok &= self.record_split(old, new);
            }
            self.fresh = fresh;
            i = j;
        }
        for &v in &touched {
            self.count[v as usize] = 0;
        }
        touched.clear();
        self.touched = touched;
        ok
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn graph(n: usize, edges: &[(usize, &str, usize)]) -> LabelledGraph {
        let mut g = LabelledGraph::new();
        for i in 0..n {
            g.add_node(format!("v{i}")).unwrap();
        }
        for &(s, l, t) in edges {
            g.add_edge(NodeIndex::new(s), NodeIndex::new(t), l);
        }
        g
    }

    #[test]
    fn cycles_of_different_labels() {
        let a = graph(3, &[(0, "A", 1), (1, "A", 2), (2, "B", 0)]);
        let b = graph(3, &[(1, "B", 2), (2, "A", 0), (0, "A", 1)]);
        let map = isomorphism(&a, &b).unwrap();
        assert_eq!(
            map,
            vec![NodeIndex::new(2), NodeIndex::new(0), NodeIndex::new(1)]
        );
        let c = graph(3, &[(0, "A", 1), (1, "B", 2), (2, "B", 0)]);
        assert!(!isomorphic(&a, &c));
    }

    #[test]
    fn parallel_edges_count() {
        let a = graph(2, &[(0, "A", 1), (0, "A", 1), (1, "A", 0)]);
        let b = graph(2, &[(0, "A", 1), (1, "A", 0), (1, "A", 0)]);
        assert!(isomorphic(&a, &b));
        let c = graph(2, &[(0, "A", 1), (1, "A", 0), (1, "A", 1)]);
        assert!(!isomorphic(&a, &c));
    }

    #[test]
    fn symmetric_graph_needs_individualisation() {
        // Two disjoint 3-cycles vs one 6-cycle: WL cannot tell them apart, search must.
        let two = graph(
            6,
            &[
                (0, "A", 1),
                (1, "A", 2),
                (2, "A", 0),
                (3, "A", 4),
                (4, "A", 5),
                (5, "A", 3),
            ],
        );
        let six = graph(
            6,
            &[
                (0, "A", 1),
                (1, "A", 2),
                (2, "A", 3),
                (3, "A", 4),
                (4, "A", 5),
                (5, "A", 0),
            ],
        );
        assert!(!isomorphic(&two, &six));
        assert!(isomorphic(&six, &six.clone()));
        assert!(isomorphic(&two, &two));
    }

    fn cycle(n: usize, shift: usize) -> LabelledGraph {
        let edges: Vec<(usize, &str, usize)> = (0..n)
            .map(|i| ((i + shift) % n, "A", (i + shift + 1) % n))
            .collect();
        graph(n, &edges)
    }

    #[test]
    fn long_cycles_are_matched_by_refinement_after_one_choice() {
        // Recomputing every colour per round made this quadratic (minutes at 100,000 nodes).
        let n = 20_000;
        let (a, b) = (cycle(n, 0), cycle(n, 7_777));
        let map = isomorphism(&a, &b).unwrap();
        for v in 0..n {
            let next = map[(v + 1) % n].index();
            assert_eq!((map[v].index() + 1) % n, next, "edges are preserved");
        }
        // The same degrees everywhere, but a path is not a cycle.
        let mut path = cycle(n, 0);
        path.retain_edges(|e| e.index() != n - 1);
        let mut loop_path = path.clone();
        loop_path.add_edge(NodeIndex::new(5), NodeIndex::new(5), "A");
        assert!(!isomorphic(&a, &loop_path));
    }

    #[test]
    fn stop_is_obeyed_on_searches_refinement_cannot_cut_short() {
        // A 2k-cycle against two k-cycles: every candidate for the first choice is refuted
        // only after refining the whole graph. `stop` ends it.
        let k = 3_000;
        let two: Vec<(usize, &str, usize)> = (0..2 * k)
            .map(|i| (i, "A", if i % k == k - 1 { i + 1 - k } else { i + 1 }))
            .collect();
        let calls = std::cell::Cell::new(0usize);
        let stop = || {
            calls.set(calls.get() + 1);
            calls.get() > 3
        };
        let r = isomorphism_within(&cycle(2 * k, 0), &graph(2 * k, &two), &stop);
        assert_eq!(r, Err(Stopped));
        assert_eq!(calls.get(), 4);
        // Small ones finish: no isomorphism.
        let two: Vec<(usize, &str, usize)> = (0..8)
            .map(|i| (i, "A", if i % 4 == 3 { i - 3 } else { i + 1 }))
            .collect();
        assert_eq!(
            isomorphism_within(&cycle(8, 0), &graph(8, &two), &never),
            Ok(None)
        );
    }

    #[test]
    fn unbalanced_classes_are_rejected_and_backtracking_finds_the_match() {
        // Two stars with one leaf swapped for a self-loop: same counts, different degrees.
        let a = graph(4, &[(0, "A", 1), (0, "A", 2), (0, "A", 3), (3, "B", 3)]);
        let b = graph(4, &[(2, "A", 0), (2, "A", 1), (2, "A", 3), (1, "B", 1)]);
        let map = isomorphism(&a, &b).unwrap();
        assert_eq!((map[0].index(), map[3].index()), (2, 1));
        let c = graph(4, &[(2, "A", 0), (2, "A", 1), (2, "A", 3), (2, "B", 2)]);
        assert!(!isomorphic(&a, &c));
        // Many isolated nodes: one choice per node, no backtracking, no copies.
        assert!(isomorphic(&graph(5_000, &[]), &graph(5_000, &[])));
    }

    #[test]
    fn empty_graphs() {
        assert!(isomorphic(&LabelledGraph::new(), &LabelledGraph::new()));
        assert!(isomorphic(&graph(4, &[]), &graph(4, &[])));
    }
}
