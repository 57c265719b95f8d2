//! Coarsest bisimulation of labelled graphs by partition refinement, O(m log n).
//!
//! Two nodes are bisimilar when, for every label `a`, each `a`-successor of one is bisimilar
//! to some `a`-successor of the other. The coarsest bisimulation (optionally refining a given
//! initial partition, whose classes are never merged) is computed in two phases:
//!
//! 1. [`signature`]: rounds of signature refinement, each a sequential O(m) pass that splits
//!    every block by its nodes' sets of `(label, successor block)`. Most graphs met in
//!    practice are stable after a handful of rounds, and then the work is done.
//! 2. [`paige_tarjan`]: when rounds stop paying (few new blocks per round, as on long chains),
//!    Paige and Tarjan's three-way splitting finishes from the partition reached, O(m log n)
//!    whatever the input.
//!
//! Beware: with a single label and no dead ends (every node has a successor), all nodes are
//! bisimilar. The Towers of Hanoi state graph (one MOVE label) collapses to one class; to keep
//! states apart, give an initial partition that says which nodes are known to differ.
//!
//! ```
//! use nsil_graph::{LabelledGraph, bisim};
//! let mut g = LabelledGraph::new();
//! for id in ["s", "t", "u"] { g.add_node(id).unwrap(); }
//! g.add_edge_by_id("s", "t", "A").unwrap();
//! g.add_edge_by_id("t", "u", "A").unwrap();
//! let p = bisim::coarsest_bisimulation(&g);
//! assert_eq!(p.num_classes, 3); // distance to the dead end tells them apart
//! ```

use petgraph::graph::NodeIndex;

use crate::error::GraphError;
use crate::graph::LabelledGraph;
use crate::stop::{never, Stopped};

mod out_edges;
pub mod paige_tarjan;
pub mod signature;

use out_edges::OutEdges;

/// A partition of a graph's nodes into bisimulation classes.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Partition {
    /// The class of each node, by node index. Classes are numbered `0..num_classes` in order
    /// of their first node.
    pub class_of: Vec<u32>,
    /// Number of classes.
    pub num_classes: usize,
}

impl Partition {
    /// Members of each class, in node order.
    pub fn members(&self) -> Vec<Vec<u32>> {
        let mut m = vec![Vec::new(); self.num_classes];
        for (v, &c) in self.class_of.iter().enumerate() {
            m[c as usize].push(v as u32);
        }
        m
    }
}

/// A minimised graph and the map from each original node to its class.
///
/// When no two nodes are bisimilar the quotient is a copy of the input with repeated
/// (source, label, target) edges removed: nodes keep their order, and so do edges, except
/// that each removal moves the last edge into the gap.
#[derive(Clone, Debug)]
pub struct Quotient {
    /// One node per class (the id and attributes of the class's first member), one edge per
    /// distinct `(class, label, class)` triple (the attributes of its first edge).
    pub graph: LabelledGraph,
    /// The class (= node index in `graph`) of each original node.
    pub class_of: Vec<u32>,
}

/// The coarsest bisimulation of `graph`.
pub fn coarsest_bisimulation(graph: &LabelledGraph) -> Partition {
    let out = OutEdges::from_graph(graph);
    unstoppable(refine_with(
        graph.node_count(),
        graph.labels().len(),
        &out,
        None,
        &never,
    ))
}

fn unstoppable<T>(r: Result<T, Stopped>) -> T {
    r.unwrap_or_else(|Stopped| unreachable!("never stops"))
}

/// The coarsest bisimulation of `graph` that refines `initial` (one class key per node, any
/// values: nodes with different keys are never merged).
pub fn coarsest_bisimulation_from(
    graph: &LabelledGraph,
    initial: &[u32],
) -> Result<Partition, GraphError> {
    check_initial(graph, initial)?;
    let out = OutEdges::from_graph(graph);
    Ok(unstoppable(refine_with(
        graph.node_count(),
        graph.labels().len(),
        &out,
        Some(initial),
        &never,
    )))
}

/// Minimises `graph` up to bisimulation: the quotient by the coarsest bisimulation.
pub fn minimise(graph: &LabelledGraph) -> Quotient {
    unstoppable(minimise_inner(graph, None, &never))
}

/// Minimises `graph` by the coarsest bisimulation refining `initial`.
pub fn minimise_from(graph: &LabelledGraph, initial: &[u32]) -> Result<Quotient, GraphError> {
    check_initial(graph, initial)?;
    Ok(unstoppable(minimise_inner(graph, Some(initial), &never)))
}

/// [`minimise_from`] (or [`minimise`] without `initial`) that calls `stop` every few
/// thousand steps of the refinement and gives up with `Err(Stopped)` once it returns true;
/// otherwise `Ok` of what the minimisation gives.
pub fn minimise_within(
    graph: &LabelledGraph,
    initial: Option<&[u32]>,
    stop: &dyn Fn() -> bool,
) -> Result<Result<Quotient, GraphError>, Stopped> {
    if let Some(init) = initial {
        if let Err(e) = check_initial(graph, init) {
            return Ok(Err(e));
        }
    }
    minimise_inner(graph, initial, stop).map(Ok)
}

fn minimise_inner(
    graph: &LabelledGraph,
    initial: Option<&[u32]>,
    stop: &dyn Fn() -> bool,
) -> Result<Quotient, Stopped> {
    let out = OutEdges::from_graph(graph);
    let p = refine_with(
        graph.node_count(),
        graph.labels().len(),
        &out,
        initial,
        stop,
    )?;
    Ok(quotient_with(graph, &out, &p))
}

/// Whether no two distinct nodes of `graph` are bisimilar.
pub fn is_minimal(graph: &LabelledGraph) -> bool {
    coarsest_bisimulation(graph).num_classes == graph.node_count()
}

/// Whether `a` and `b` are bisimilar: some bisimulation relates every node of `a` to a node of
/// `b` and every node of `b` to a node of `a` (labels are compared by name).
pub fn bisimilar(a: &LabelledGraph, b: &LabelledGraph) -> bool {
    let (n, labels, triples) = disjoint_union(a, b);
    let p = refine(n, labels, &triples, None);
    let na = a.node_count();
    let mut seen = vec![0u8; p.num_classes];
    for (v, &c) in p.class_of.iter().enumerate() {
        seen[c as usize] |= if v < na { 1 } else { 2 };
    }
    seen.iter().all(|&s| s == 3)
}

/// Builds the quotient of `graph` by a partition of its nodes (normally a bisimulation).
pub fn quotient(graph: &LabelledGraph, partition: &Partition) -> Quotient {
    quotient_with(graph, &OutEdges::from_graph(graph), partition)
}

/// [`quotient`] given the graph's out-edges grouped by source.
fn quotient_with(graph: &LabelledGraph, out_edges: &OutEdges, partition: &Partition) -> Quotient {
    let k = partition.num_classes;
    let class_of = &partition.class_of;
    let mut rep = vec![u32::MAX; k];
    for (v, &c) in class_of.iter().enumerate() {
        if rep[c as usize] == u32::MAX {
            rep[c as usize] = v as u32;
        }
    }
    // Each representative's out-edges as (label, target class, edge), sorted and deduplicated
    // so that each distinct triple keeps its first edge; classes' rows end at per_class[c + 1].
    let mut out: Vec<(u32, u32, u32)> = Vec::with_capacity(out_edges.rows().len());
    let mut per_class = vec![0usize; k + 1];
    let mut row: Vec<(u32, u32, u32)> = Vec::new();
    for (c, &r) in rep.iter().enumerate() {
        row.clear();
        row.extend(
            out_edges
                .of(r as usize)
                .iter()
                .map(|&(l, t, e)| (l, class_of[t as usize], e)),
        );
        row.sort_unstable();
        let mut prev: Option<(u32, u32)> = None;
        for &(l, t, e) in &row {
            if prev != Some((l, t)) {
                out.push((l, t, e));
                prev = Some((l, t));
            }
        }
        per_class[c + 1] = out.len();
    }
    let kept = out.len();
    let edge_count = graph.edge_count();
    if k == graph.node_count() {
        // Discrete partition: the quotient is the graph itself less repeated edges, and
        // copying it is much cheaper than rebuilding it edge by edge.
        let mut q = graph.clone();
        if kept < edge_count {
            let mut keep = vec![false; edge_count];
            for &(_, _, e) in &out[..kept] {
                keep[e as usize] = true;
            }
            q.retain_edges(|e| keep[e.index()]);
        }
        return Quotient {
            graph: q,
            class_of: partition.class_of.clone(),
        };
    }
    let mut q = LabelledGraph::with_capacity(k, kept);
    q.attrs = graph.attrs.clone();
    for l in graph.labels() {
        q.intern_label(l);
    }
    for &r in &rep {
        let node = graph.node(NodeIndex::new(r as usize));
        q.add_node_with(node.id.clone(), node.attrs.clone())
            .expect("representatives have distinct ids");
    }
    let edge_data = graph.petgraph();
    for c in 0..k {
        for &(l, t, e) in &out[per_class[c]..per_class[c + 1]] {
            let attrs = edge_data[petgraph::graph::EdgeIndex::new(e as usize)]
                .attrs()
                .clone();
            q.add_edge_raw(NodeIndex::new(c), NodeIndex::new(t as usize), l, attrs);
        }
    }
    Quotient {
        graph: q,
        class_of: partition.class_of.clone(),
    }
}

fn check_initial(graph: &LabelledGraph, initial: &[u32]) -> Result<(), GraphError> {
    if initial.len() != graph.node_count() {
        return Err(GraphError::PartitionSize {
            expected: graph.node_count(),
            got: initial.len(),
        });
    }
    Ok(())
}

/// Nodes of `a` then of `b`, labels unified by name.
pub(crate) fn disjoint_union(
    a: &LabelledGraph,
    b: &LabelledGraph,
) -> (usize, usize, Vec<(u32, u32, u32)>) {
    let (la, lb, labels) = crate::graph::unify_labels(a, b);
    let na = a.node_count() as u32;
    let mut triples = Vec::with_capacity(a.edge_count() + b.edge_count());
    triples.extend(
        a.triples()
            .into_iter()
            .map(|(s, l, t)| (s, la[l as usize], t)),
    );
    triples.extend(
        b.triples()
            .into_iter()
            .map(|(s, l, t)| (s + na, lb[l as usize], t + na)),
    );
    (a.node_count() + b.node_count(), labels, triples)
}

/// The coarsest bisimulation of the labelled transition system on nodes `0..n` with edges
/// `(source, label, target)` (labels in `0..num_labels`), refining `initial` if given.
///
/// This is the engine behind [`coarsest_bisimulation`]; use it directly on compact data.
/// A few rounds of signature refinement ([`signature`]) run first: they are sequential passes
/// that settle most graphs met in practice (random graphs, state graphs) outright, and when
/// they stop making progress, Paige–Tarjan ([`paige_tarjan`]) finishes from their partition,
/// which keeps the worst case at O(m log n).
///
/// # Panics
/// If an edge names a node `>= n` or a label `>= num_labels`, if `initial` does not have `n`
/// entries, or if there are `u32::MAX` or more edges.
pub fn refine(
    n: usize,
    num_labels: usize,
    edges: &[(u32, u32, u32)],
    initial: Option<&[u32]>,
) -> Partition {
    assert!(edges.len() < u32::MAX as usize, "too many edges");
    for &(s, l, t) in edges {
        assert!(
            (s as usize) < n && (t as usize) < n && (l as usize) < num_labels,
            "edge out of range"
        );
    }
    unstoppable(refine_with(
        n,
        num_labels,
        &OutEdges::new(n, edges),
        initial,
        &never,
    ))
}

/// [`refine`] given the edges grouped by source as well, asking `stop` as it goes.
fn refine_with(
    n: usize,
    num_labels: usize,
    out: &OutEdges,
    initial: Option<&[u32]>,
    stop: &dyn Fn() -> bool,
) -> Result<Partition, Stopped> {
    let (mut class_of, mut k) = match initial {
        Some(i) => {
            assert_eq!(i.len(), n, "initial partition size");
            signature::canonical(i)
        }
        None => (vec![0u32; n], usize::from(n > 0)),
    };
    if signature::refine_rounds(n, num_labels, out, &mut class_of, &mut k, stop)? {
        return Ok(Partition {
            class_of,
            num_classes: k,
        });
    }
    let edges = out.triples();
    let (class_of, num_classes) =
        paige_tarjan::coarsest_stable_within(n, num_labels, &edges, &class_of, stop)?;
    Ok(Partition {
        class_of,
        num_classes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chain_is_minimal_and_cycle_collapses() {
        let chain = refine(4, 1, &[(0, 0, 1), (1, 0, 2), (2, 0, 3)], None);
        assert_eq!(chain.num_classes, 4);
        let cycle = refine(3, 1, &[(0, 0, 1), (1, 0, 2), (2, 0, 0)], None);
        assert_eq!(cycle.num_classes, 1);
    }

    #[test]
    fn three_way_split_is_needed() {
        // 0 -a-> {2}, 1 -a-> {2, 3}, 4 -a-> {3}; 2 and 3 differ (2 is a dead end).
        let p = refine(
            5,
            2,
            &[(0, 0, 2), (1, 0, 2), (1, 0, 3), (4, 0, 3), (3, 1, 3)],
            None,
        );
        assert_ne!(p.class_of[0], p.class_of[1]);
        assert_ne!(p.class_of[1], p.class_of[4]);
        assert_ne!(p.class_of[0], p.class_of[4]);
    }

    #[test]
    fn initial_partition_is_respected() {
        let p = refine(3, 1, &[(0, 0, 1), (1, 0, 2), (2, 0, 0)], Some(&[5, 5, 9]));
        assert_eq!(p.num_classes, 3);
        assert_eq!(p.class_of, vec![0, 1, 2]);
    }

    #[test]
    fn minimise_within_stops_when_asked_and_checks_the_partition_first() {
        // A long chain: signature rounds stop paying, Paige–Tarjan takes over; both ask.
        let mut g = LabelledGraph::new();
        for i in 0..50_000 {
            g.add_node(format!("v{i}")).unwrap();
        }
        for i in 0..49_999 {
            g.add_edge(NodeIndex::new(i), NodeIndex::new(i + 1), "A");
        }
        let calls = std::cell::Cell::new(0usize);
        let stop = || {
            calls.set(calls.get() + 1);
            calls.get() > 30
        };
        assert!(matches!(minimise_within(&g, None, &stop), Err(Stopped)));
        assert_eq!(calls.get(), 31);
        let q = minimise_within(&g, None, &never).unwrap().unwrap();
        assert_eq!(q.graph.node_count(), 50_000);
        assert!(matches!(
            minimise_within(&g, Some(&[0, 1]), &never),
            Ok(Err(GraphError::PartitionSize { got: 2, .. }))
        ));
    }

    #[test]
    fn empty_graph() {
        let p = refine(0, 0, &[], None);
        assert_eq!(p.num_classes, 0);
    }
}
