//! # nsil_graph
//!
//! The graph core of nsil: labelled directed multigraphs whose nodes are high-level states
//! (each may carry a snapshot reference) and whose edges are skill transitions labelled with
//! the skill's name.
//!
//! - [`graph`]: the [`LabelledGraph`] type (on petgraph), built, queried and iterated.
//! - [`bisim`]: coarsest bisimulation by label-aware Paige–Tarjan partition refinement,
//!   O(m log n); quotient graphs, minimality and bisimilarity tests.
//! - [`iso`]: labelled-multigraph isomorphism by colour refinement and individualisation,
//!   returning the node mapping (used to verify learned domains node for node).
//! - [`io`]: versioned JSON read/write with positioned errors, DOT export.
//! - [`generate`]: seeded random graphs for benchmarks and tests.
//! - [`stop`]: how long computations are told to give up (deadlines, Ctrl-C).
//!
//! ```
//! use nsil_graph::{LabelledGraph, bisim};
//!
//! let mut g = LabelledGraph::new();
//! for id in ["a", "b1", "b2", "c1", "c2"] {
//!     g.add_node(id).unwrap();
//! }
//! // `a` has two MOVE successors that each lead to a dead end: they are bisimilar.
//! g.add_edge_by_id("a", "b1", "MOVE").unwrap();
//! g.add_edge_by_id("a", "b2", "MOVE").unwrap();
//! g.add_edge_by_id("b1", "c1", "WAIT").unwrap();
//! g.add_edge_by_id("b2", "c2", "WAIT").unwrap();
//! let q = bisim::minimise(&g);
//! assert_eq!(q.graph.node_count(), 3);
//! assert_eq!(q.graph.edge_count(), 2);
//! assert_eq!(q.class_of[1], q.class_of[2]);
//! ```
#![warn(missing_docs)]

pub mod bisim;
pub mod error;
pub mod generate;
pub mod graph;
pub mod io;
pub mod iso;
mod partition;
pub mod stop;

pub use bisim::{bisimilar, coarsest_bisimulation, is_minimal, minimise, Partition, Quotient};
pub use error::{FormatError, GraphError, ReadError};
pub use graph::{Attrs, EdgeIndex, EdgeView, LabelId, LabelledGraph, Node, NodeIndex};
pub use iso::{isomorphic, isomorphism, isomorphism_within};
pub use stop::Stopped;
