//! `nsil._core.Graph` and the graph algorithms: bisimulation, isomorphism, generators.

use std::path::PathBuf;
use std::sync::atomic::Ordering;
use std::time::Instant;

use nsil_graph::{bisim, generate, io, iso, Attrs, LabelledGraph, Stopped};
use nsil_graph::{EdgeIndex, NodeIndex};
use pyo3::exceptions::{PyIndexError, PyValueError};
use pyo3::prelude::*;

use crate::errors::{
    format_error, graph_error, io_error, nsil_error, read_error, time_limit_error,
};
use crate::guard::{guard, interruptible, limit_for};

fn parse_attrs(json: Option<&str>) -> PyResult<Attrs> {
    match json {
        None => Ok(Attrs::new()),
        Some(text) => match serde_json::from_str::<serde_json::Value>(text) {
            Ok(serde_json::Value::Object(m)) => Ok(m),
            Ok(_) => Err(PyValueError::new_err("attributes must be a JSON object")),
            Err(e) => Err(PyValueError::new_err(format!(
                "attributes are not valid JSON: {e}"
            ))),
        },
    }
}

fn attrs_json(a: &Attrs) -> String {
    serde_json::to_string(a).expect("JSON maps always serialise")
}

/// A labelled directed multigraph of high-level states (wrapped by `nsil.Graph`).
#[pyclass(name = "Graph", module = "nsil._core")]
#[derive(Clone)]
pub(crate) struct PyGraph {
    pub(crate) inner: LabelledGraph,
}

impl PyGraph {
    fn node_index(&self, py: Python<'_>, id: &str) -> PyResult<NodeIndex> {
        self.inner.require(id).map_err(|e| graph_error(py, &e))
    }
}

#[pymethods]
impl PyGraph {
    #[new]
    #[pyo3(signature = (attrs_json=None))]
    fn new(attrs_json: Option<&str>) -> PyResult<Self> {
        guard(|| {
            let mut inner = LabelledGraph::new();
            inner.attrs = parse_attrs(attrs_json)?;
            Ok(PyGraph { inner })
        })
    }

    /// Adds a node; returns its index.
    #[pyo3(signature = (id, attrs_json=None))]
    fn add_node(&mut self, py: Python<'_>, id: &str, attrs_json: Option<&str>) -> PyResult<usize> {
        guard(|| {
            if id.is_empty() {
                return Err(nsil_error(
                    py,
                    "GraphError",
                    "node id must not be empty",
                    None,
                ));
            }
            let attrs = parse_attrs(attrs_json)?;
            self.inner
                .add_node_with(id, attrs)
                .map(|ix| ix.index())
                .map_err(|e| graph_error(py, &e))
        })
    }

    /// Adds an edge between existing nodes; returns its index.
    #[pyo3(signature = (source, target, label, attrs_json=None))]
    fn add_edge(
        &mut self,
        py: Python<'_>,
        source: &str,
        target: &str,
        label: &str,
        attrs_json: Option<&str>,
    ) -> PyResult<usize> {
        guard(|| {
            if label.is_empty() {
                return Err(nsil_error(
                    py,
                    "GraphError",
                    "edge label must not be empty",
                    None,
                ));
            }
            let attrs = parse_attrs(attrs_json)?;
            self.inner
                .add_edge_by_id_with(source, target, label, attrs)
                .map(|e| e.index())
                .map_err(|e| graph_error(py, &e))
        })
    }

    #[getter]
    fn num_nodes(&self) -> usize {
        self.inner.node_count()
    }

    #[getter]
    fn num_edges(&self) -> usize {
        self.inner.edge_count()
    }

    /// Edge labels in first-use order.
    fn labels(&self) -> Vec<String> {
        self.inner.labels().to_vec()
    }

    /// Node ids in index order.
    fn node_ids(&self) -> Vec<String> {
        self.inner.nodes().map(|(_, n)| n.id.clone()).collect()
    }

    fn has_node(&self, id: &str) -> bool {
        self.inner.find(id).is_some()
    }

    /// The index of a node.
    fn node_index_of(&self, py: Python<'_>, id: &str) -> PyResult<usize> {
        guard(|| self.node_index(py, id).map(|i| i.index()))
    }

    /// A node's attributes as JSON.
    fn node_attrs_json(&self, py: Python<'_>, id: &str) -> PyResult<String> {
        guard(|| Ok(attrs_json(&self.inner.node(self.node_index(py, id)?).attrs)))
    }

    /// Replaces a node's attributes.
    fn set_node_attrs_json(&mut self, py: Python<'_>, id: &str, attrs_json: &str) -> PyResult<()> {
        guard(|| {
            let ix = self.node_index(py, id)?;
            *self.inner.node_attrs_mut(ix) = parse_attrs(Some(attrs_json))?;
            Ok(())
        })
    }

    /// Edges as (source id, target id, label) in index order.
    fn edge_list(&self) -> Vec<(String, String, String)> {
        self.inner
            .edges()
            .map(|e| {
                (
                    self.inner.node(e.source).id.clone(),
                    self.inner.node(e.target).id.clone(),
                    self.inner.label_name(e.label).to_owned(),
                )
            })
            .collect()
    }

    /// An edge's attributes as JSON.
    fn edge_attrs_json(&self, index: usize) -> PyResult<String> {
        guard(|| {
            if index >= self.inner.edge_count() {
                return Err(PyIndexError::new_err(format!(
                    "edge index {index} out of range (graph has {} edges)",
                    self.inner.edge_count()
                )));
            }
            Ok(attrs_json(
                self.inner.petgraph()[EdgeIndex::new(index)].attrs(),
            ))
        })
    }

    /// Out-edges of a node as (label, target id).
    fn out_edges(&self, py: Python<'_>, id: &str) -> PyResult<Vec<(String, String)>> {
        guard(|| {
            let ix = self.node_index(py, id)?;
            let mut out: Vec<(usize, String, String)> = self
                .inner
                .out_edges(ix)
                .map(|e| {
                    (
                        e.index.index(),
                        self.inner.label_name(e.label).to_owned(),
                        self.inner.node(e.target).id.clone(),
                    )
                })
                .collect();
            out.sort_by_key(|x| x.0);
            Ok(out.into_iter().map(|(_, l, t)| (l, t)).collect())
        })
    }

    #[getter]
    fn get_attrs_json(&self) -> String {
        attrs_json(&self.inner.attrs)
    }

    #[setter]
    fn set_attrs_json(&mut self, value: &str) -> PyResult<()> {
        guard(|| {
            self.inner.attrs = parse_attrs(Some(value))?;
            Ok(())
        })
    }

    /// The graph as JSON text (format version 1).
    fn to_json(&self) -> String {
        io::to_json_string(&self.inner)
    }

    /// The graph in Graphviz DOT syntax.
    fn to_dot(&self) -> String {
        io::to_dot(&self.inner)
    }

    /// Writes JSON to `path` atomically.
    fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        guard(|| {
            py.detach(|| io::save_json(&self.inner, &path))
                .map_err(|e| io_error(&e, &path))
        })
    }

    /// Writes DOT to `path` atomically.
    fn save_dot(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        guard(|| {
            py.detach(|| io::save_dot(&self.inner, &path))
                .map_err(|e| io_error(&e, &path))
        })
    }

    /// Reads a JSON graph file.
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<PyGraph> {
        guard(|| {
            py.detach(|| io::read_json(&path))
                .map(|inner| PyGraph { inner })
                .map_err(|e| read_error(py, &e))
        })
    }

    /// Parses JSON text.
    #[staticmethod]
    fn from_json(py: Python<'_>, text: &str) -> PyResult<PyGraph> {
        guard(|| {
            io::from_json_str(text)
                .map(|inner| PyGraph { inner })
                .map_err(|e| format_error(py, &e))
        })
    }

    fn copy(&self) -> PyGraph {
        self.clone()
    }
}

/// Coarsest bisimulation quotient: (quotient graph, class of each node by index).
/// Interruptible (Ctrl-C).
#[pyfunction]
#[pyo3(signature = (graph, initial=None))]
pub(crate) fn minimise(
    py: Python<'_>,
    graph: &PyGraph,
    initial: Option<Vec<u32>>,
) -> PyResult<(PyGraph, Vec<u32>)> {
    guard(|| {
        let g = &graph.inner;
        let outcome = interruptible(py, |cancel| {
            bisim::minimise_within(g, initial.as_deref(), &|| cancel.load(Ordering::Relaxed))
        })?;
        match outcome {
            Ok(Ok(q)) => Ok((PyGraph { inner: q.graph }, q.class_of)),
            Ok(Err(e)) => Err(graph_error(py, &e)),
            // The flag is only raised on an interrupt, which `interruptible` returned.
            Err(Stopped) => Err(nsil_error(
                py,
                "InternalError",
                "minimisation stopped without being asked to (please report this)",
                None,
            )),
        }
    })
}

/// Whether no two nodes are bisimilar.
#[pyfunction]
pub(crate) fn is_minimal(py: Python<'_>, graph: &PyGraph) -> PyResult<bool> {
    guard(|| Ok(py.detach(|| bisim::is_minimal(&graph.inner))))
}

/// Whether every node of each graph is bisimilar to a node of the other.
#[pyfunction]
pub(crate) fn bisimilar(py: Python<'_>, a: &PyGraph, b: &PyGraph) -> PyResult<bool> {
    guard(|| Ok(py.detach(|| bisim::bisimilar(&a.inner, &b.inner))))
}

/// An isomorphism from `a` to `b` as the image index of each node of `a`, or None; raises
/// `TimeLimitExceeded` after `timeout` seconds. Interruptible (Ctrl-C).
#[pyfunction]
#[pyo3(signature = (a, b, timeout=None))]
pub(crate) fn isomorphism(
    py: Python<'_>,
    a: &PyGraph,
    b: &PyGraph,
    timeout: Option<&Bound<'_, PyAny>>,
) -> PyResult<Option<Vec<usize>>> {
    guard(|| {
        let limit = limit_for(py, timeout, Instant::now())?;
        let (ga, gb) = (&a.inner, &b.inner);
        let outcome = interruptible(py, |cancel| {
            let limit = limit.clone().with_cancel(cancel);
            iso::isomorphism_within(ga, gb, &|| limit.expired())
        })?;
        match outcome {
            Ok(m) => Ok(m.map(|m| m.into_iter().map(|v| v.index()).collect())),
            Err(Stopped) => Err(time_limit_error(py, limit.seconds(), "isomorphism")),
        }
    })
}

/// A seeded random graph: `n` nodes with `out_degree` uniform edges each, `labels` labels.
#[pyfunction]
pub(crate) fn random_graph(
    py: Python<'_>,
    n: usize,
    out_degree: usize,
    labels: u32,
    seed: u64,
) -> PyResult<PyGraph> {
    generated(py, || generate::random_graph(n, out_degree, labels, seed))
}

/// A random `core`-node graph blown up into `core * copies` nodes with the same quotient.
#[pyfunction]
pub(crate) fn replicated_graph(
    py: Python<'_>,
    core: usize,
    copies: usize,
    out_degree: usize,
    labels: u32,
    seed: u64,
) -> PyResult<PyGraph> {
    generated(py, || {
        generate::replicated_graph(core, copies, out_degree, labels, seed)
    })
}

/// A generated graph, made without holding the GIL.
fn generated(py: Python<'_>, make: impl FnOnce() -> LabelledGraph + Send) -> PyResult<PyGraph> {
    guard(|| {
        Ok(PyGraph {
            inner: py.detach(make),
        })
    })
}
