//! `nsil._core`: the Python bindings of the nsil Rust crates.
//!
//! A thin layer: it converts arguments, releases the GIL around long computations, and turns
//! every Rust error into an exception of `nsil.errors`. No Rust panic crosses into Python:
//! each entry point runs under [`guard`], which converts a panic into `nsil.errors.InternalError`,
//! and the module installs a panic hook that prints nothing, so not even a bug writes a
//! backtrace to the user's terminal (the message and its place go into the exception).
//!
//! Long computations (planning, state graphs, isomorphism, minimisation) run through
//! [`interruptible`]: on a worker thread, while the calling thread checks Python's signals, so
//! Ctrl-C stops them within a fraction of a second. Every time limit is converted once, by
//! [`limit_for`], into a [`Limit`] that bounds the whole call. Attributes travel as JSON
//! text; the Python package (`python/nsil`) wraps this module in the typed, documented API
//! users call.

use std::any::Any;
use std::cell::RefCell;
use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use nsil_graph::error::{FormatError, GraphError, ReadError};
use nsil_graph::{bisim, generate, io, iso, Attrs, LabelledGraph, Stopped};
use nsil_graph::{EdgeIndex, NodeIndex};
use nsil_plan::parse::ParseError;
use nsil_plan::Limit;
use pyo3::exceptions::{
    PyFileNotFoundError, PyIndexError, PyOSError, PyPermissionError, PyValueError,
};
use pyo3::prelude::*;
use pyo3::types::PyDict;

thread_local! {
    /// The message and place of the latest panic on this thread, kept by the quiet hook.
    static LAST_PANIC: RefCell<Option<String>> = const { RefCell::new(None) };
}

/// The text of a panic caught on a worker thread, re-raised on the calling thread.
struct Panicked(String);

fn payload_text(payload: &(dyn Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
}

/// Replaces the default panic hook (which prints the message and a backtrace to stderr) by
/// one that prints nothing and records the message and its place for [`guard`]. The hook
/// is this library's own: other extensions in the process keep theirs.
fn install_quiet_panic_hook() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        std::panic::set_hook(Box::new(|info| {
            let place = info
                .location()
                .map(|l| format!(" at {}:{}", l.file(), l.line()))
                .unwrap_or_default();
            let text = format!("{}{place}", payload_text(info.payload()));
            let _ = LAST_PANIC.try_with(|p| *p.borrow_mut() = Some(text));
        }));
    });
}

/// What a caught panic said: the text a worker re-raised, or the hook's record of the panic
/// on this thread (message and place), or the bare payload.
fn panic_text(payload: Box<dyn Any + Send>) -> String {
    let recorded = LAST_PANIC
        .try_with(|p| p.borrow_mut().take())
        .ok()
        .flatten();
    match payload.downcast_ref::<Panicked>() {
        Some(Panicked(text)) => text.clone(),
        None => recorded.unwrap_or_else(|| payload_text(&*payload)),
    }
}

/// Runs `f`, converting a Rust panic into `nsil.errors.InternalError`.
fn guard<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(payload) => {
            let msg = panic_text(payload);
            Err(Python::attach(|py| {
                nsil_error(
                    py,
                    "InternalError",
                    &format!("internal error in nsil's Rust core: {msg} (please report this)"),
                    None,
                )
            }))
        }
    }
}

/// How often a call waiting for its worker checks Python's signals.
const SIGNAL_POLL: Duration = Duration::from_millis(50);

/// Stack size of worker threads (the main thread's is 8 MiB; a worker's default only 2).
const WORKER_STACK: usize = 64 << 20;

/// Runs `work` on a worker thread with the GIL released, while this thread checks Python's
/// signals every [`SIGNAL_POLL`]. When a signal handler raises (Ctrl-C raises
/// `KeyboardInterrupt`), the cancel flag `work` was given is raised, the worker is waited
/// for (it stops at its next check of the flag, within milliseconds) and the exception is
/// returned. A panic in the worker is re-raised on this thread, for [`guard`].
fn interruptible<T: Send>(
    py: Python<'_>,
    work: impl FnOnce(Arc<AtomicBool>) -> T + Send,
) -> PyResult<T> {
    let cancel = Arc::new(AtomicBool::new(false));
    let flag = cancel.clone();
    // Set by the worker as its last act, before it wakes the caller (a thread that has
    // returned its value may not count as finished yet).
    let done = AtomicBool::new(false);
    let caller = std::thread::current();
    std::thread::scope(|scope| {
        let done = &done;
        let worker = std::thread::Builder::new()
            .name("nsil-worker".into())
            .stack_size(WORKER_STACK)
            .spawn_scoped(scope, move || {
                let r = catch_unwind(AssertUnwindSafe(|| work(flag))).map_err(panic_text);
                done.store(true, Ordering::Release);
                caller.unpark();
                r
            })
            .map_err(|e| PyOSError::new_err(format!("cannot start a worker thread: {e}")))?;
        let mut interrupt = None;
        while !done.load(Ordering::Acquire) {
            py.detach(|| std::thread::park_timeout(SIGNAL_POLL));
            if done.load(Ordering::Acquire) {
                break;
            }
            if let Err(e) = py.check_signals() {
                cancel.store(true, Ordering::Relaxed);
                interrupt = Some(e);
                break;
            }
        }
        let value = match py.detach(move || worker.join()) {
            Ok(Ok(v)) => v,
            Ok(Err(text)) => resume_unwind(Box::new(Panicked(text))),
            Err(payload) => resume_unwind(payload), // the worker catches its panics
        };
        interrupt.map_or(Ok(value), Err)
    })
}

/// The limit of a call that started at `start` with `timeout` seconds: the one conversion of
/// a timeout every entry point uses. `None`, +inf and values whose deadline cannot be
/// represented (centuries away) are no limit; NaN and negative values are bad input, and
/// anything but an int or a float is `InputTypeError`.
fn limit_for(
    py: Python<'_>,
    timeout: Option<&Bound<'_, PyAny>>,
    start: Instant,
) -> PyResult<Limit> {
    let seconds = match timeout {
        None => None,
        Some(t) => match t.extract::<f64>() {
            Ok(s) if !t.is_instance_of::<pyo3::types::PyBool>() => Some(s),
            // An int beyond any float: a limit too far away to matter, or negative.
            Err(_) if t.is_instance_of::<pyo3::types::PyInt>() => Some(if t.gt(0)? {
                f64::INFINITY
            } else {
                f64::NEG_INFINITY
            }),
            _ => {
                let kind = t
                    .get_type()
                    .name()
                    .map_or_else(|_| "?".into(), |n| n.to_string());
                return Err(nsil_error(
                    py,
                    "InputTypeError",
                    &format!("timeout must be a number of seconds, not {kind}"),
                    None,
                ));
            }
        },
    };
    match seconds {
        None => Ok(Limit::none()),
        Some(t) if t.is_nan() || t < 0.0 => Err(input_error(
            py,
            &format!(
                "timeout must be a non-negative number of seconds, not {}",
                if t.is_nan() {
                    "nan".into()
                } else {
                    t.to_string()
                }
            ),
        )),
        Some(t) => Ok(Limit::after(start, Duration::try_from_secs_f64(t).ok())),
    }
}

/// `nsil.errors.InputError` with a plain message (no file involved).
fn input_error(py: Python<'_>, message: &str) -> PyErr {
    nsil_error(py, "InputError", message, None)
}

/// `nsil.errors.TimeLimitExceeded` for `stage`, which ran out of its `seconds`.
fn time_limit_error(py: Python<'_>, seconds: f64, stage: &str) -> PyErr {
    let kwargs = PyDict::new(py);
    let set = || -> PyResult<()> {
        kwargs.set_item("seconds", seconds)?;
        kwargs.set_item("stage", stage)?;
        Ok(())
    };
    if let Err(err) = set() {
        return err;
    }
    let message = format!("no result within the time limit of {seconds:.3} s ({stage})");
    nsil_error(py, "TimeLimitExceeded", &message, Some(&kwargs))
}

/// An instance of `nsil.errors.<class>` as a `PyErr`, built with `message` and keyword args.
fn nsil_error(
    py: Python<'_>,
    class: &str,
    message: &str,
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyErr {
    let build = || -> PyResult<PyErr> {
        let cls = py.import("nsil.errors")?.getattr(class)?;
        let exc = cls.call((message,), kwargs)?;
        Ok(PyErr::from_value(exc))
    };
    build().unwrap_or_else(|e| e)
}

fn format_error(py: Python<'_>, e: &FormatError) -> PyErr {
    let kwargs = PyDict::new(py);
    let set = || -> PyResult<()> {
        kwargs.set_item("path", e.path.as_ref().map(|p| p.display().to_string()))?;
        kwargs.set_item("line", e.line)?;
        kwargs.set_item("column", e.column)?;
        Ok(())
    };
    if let Err(err) = set() {
        return err;
    }
    nsil_error(py, "GraphFormatError", &e.reason, Some(&kwargs))
}

fn graph_error(py: Python<'_>, e: &GraphError) -> PyErr {
    nsil_error(py, "GraphError", &e.to_string(), None)
}

fn io_error(e: &std::io::Error, path: &std::path::Path) -> PyErr {
    if e.kind() == std::io::ErrorKind::InvalidInput {
        // The writer refused the path (a symlink, FIFO, device or folder); it names it.
        return Python::attach(|py| nsil_error(py, "OutputError", &e.to_string(), None));
    }
    let msg = format!("{}: {e}", path.display());
    match e.kind() {
        std::io::ErrorKind::NotFound => PyFileNotFoundError::new_err(msg),
        std::io::ErrorKind::PermissionDenied => PyPermissionError::new_err(msg),
        _ => PyOSError::new_err(msg),
    }
}

fn read_error(py: Python<'_>, e: &ReadError) -> PyErr {
    match e {
        ReadError::Io { path, source } => io_error(source, path),
        ReadError::Format(f) => format_error(py, f),
    }
}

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
struct PyGraph {
    inner: LabelledGraph,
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
fn minimise(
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
fn is_minimal(py: Python<'_>, graph: &PyGraph) -> PyResult<bool> {
    guard(|| Ok(py.detach(|| bisim::is_minimal(&graph.inner))))
}

/// Whether every node of each graph is bisimilar to a node of the other.
#[pyfunction]
fn bisimilar(py: Python<'_>, a: &PyGraph, b: &PyGraph) -> PyResult<bool> {
    guard(|| Ok(py.detach(|| bisim::bisimilar(&a.inner, &b.inner))))
}

/// An isomorphism from `a` to `b` as the image index of each node of `a`, or None; raises
/// `TimeLimitExceeded` after `timeout` seconds. Interruptible (Ctrl-C).
#[pyfunction]
#[pyo3(signature = (a, b, timeout=None))]
fn isomorphism(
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
fn random_graph(
    py: Python<'_>,
    n: usize,
    out_degree: usize,
    labels: u32,
    seed: u64,
) -> PyResult<PyGraph> {
    guard(|| {
        Ok(PyGraph {
            inner: py.detach(|| generate::random_graph(n, out_degree, labels, seed)),
        })
    })
}

/// A random `core`-node graph blown up into `core * copies` nodes with the same quotient.
#[pyfunction]
fn replicated_graph(
    py: Python<'_>,
    core: usize,
    copies: usize,
    out_degree: usize,
    labels: u32,
    seed: u64,
) -> PyResult<PyGraph> {
    guard(|| {
        Ok(PyGraph {
            inner: py.detach(|| generate::replicated_graph(core, copies, out_degree, labels, seed)),
        })
    })
}

fn pddl_error(py: Python<'_>, e: &nsil_plan::PddlError) -> PyErr {
    let kwargs = PyDict::new(py);
    let set = || -> PyResult<()> {
        let path = e.path.clone().unwrap_or_else(|| {
            match e.input {
                nsil_plan::Source::Domain => "<domain>",
                nsil_plan::Source::Problem => "<problem>",
            }
            .to_owned()
        });
        kwargs.set_item("path", path)?;
        kwargs.set_item("line", e.pos.line)?;
        kwargs.set_item("column", e.pos.column)?;
        Ok(())
    };
    if let Err(err) = set() {
        return err;
    }
    nsil_error(py, "PddlError", &e.reason, Some(&kwargs))
}

fn plan_error(
    py: Python<'_>,
    e: nsil_plan::PlanError,
    paths: (Option<&str>, Option<&str>),
) -> PyErr {
    use nsil_plan::PlanError as E;
    match e {
        E::Pddl(mut p) => {
            let path = match p.input {
                nsil_plan::Source::Domain => paths.0,
                nsil_plan::Source::Problem => paths.1,
            };
            if let Some(path) = path {
                p = p.with_path(path);
            }
            pddl_error(py, &p)
        }
        E::Unsolvable(r) => nsil_error(py, "Unsolvable", &format!("unsolvable: {r}"), None),
        E::Incomplete(r) => nsil_error(py, "SearchFailed", &r, None),
        E::Options(r) => input_error(py, &r),
        ref t @ E::Timeout {
            seconds,
            stage,
            stats,
        } => {
            let kwargs = PyDict::new(py);
            let set = || -> PyResult<()> {
                kwargs.set_item("seconds", seconds)?;
                kwargs.set_item("stage", stage)?;
                kwargs.set_item("expanded", stats.expanded)?;
                kwargs.set_item("evaluated", stats.evaluated)?;
                Ok(())
            };
            if let Err(err) = set() {
                return err;
            }
            nsil_error(py, "PlanningTimeout", &t.to_string(), Some(&kwargs))
        }
    }
}

/// The result of `plan`, as plain values for the Python layer.
type PlanTuple = (
    Vec<(String, Vec<String>)>,
    String,
    u64,
    u64,
    u64,
    usize,
    usize,
    f64,
    f64,
);

/// Plans; returns (steps, search, expanded, evaluated, generated, facts, operators,
/// ground seconds, search seconds). `timeout` bounds the whole call, parsing included.
/// Interruptible (Ctrl-C).
#[pyfunction]
#[pyo3(signature = (domain, problem, domain_path=None, problem_path=None, search="ff", heuristic=None, timeout=None))]
#[allow(clippy::too_many_arguments)]
fn plan(
    py: Python<'_>,
    domain: &str,
    problem: &str,
    domain_path: Option<&str>,
    problem_path: Option<&str>,
    search: &str,
    heuristic: Option<&str>,
    timeout: Option<&Bound<'_, PyAny>>,
) -> PyResult<PlanTuple> {
    guard(|| {
        let start = Instant::now();
        let search = match search {
            "ff" => nsil_plan::SearchMode::Ff,
            "ehc" => nsil_plan::SearchMode::Ehc,
            "gbfs" => nsil_plan::SearchMode::Gbfs,
            "optimal" => nsil_plan::SearchMode::Optimal,
            other => {
                return Err(input_error(
                    py,
                    &format!(
                        "search must be \"ff\", \"ehc\", \"gbfs\" or \"optimal\", not {other:?}"
                    ),
                ))
            }
        };
        let heuristic = match heuristic {
            None => None,
            Some("ff") => Some(nsil_plan::HeuristicKind::Ff),
            Some("add") => Some(nsil_plan::HeuristicKind::Add),
            Some("max") => Some(nsil_plan::HeuristicKind::Max),
            Some("lmcut") => Some(nsil_plan::HeuristicKind::LmCut),
            Some(other) => {
                return Err(input_error(
                    py,
                    &format!(
                        "heuristic must be \"ff\", \"add\", \"max\" or \"lmcut\", not {other:?}"
                    ),
                ))
            }
        };
        let limit = limit_for(py, timeout, start)?;
        let options = nsil_plan::Options {
            search,
            heuristic,
            timeout: None, // `limit` is the limit
        };
        let result = interruptible(py, move |cancel| {
            nsil_plan::plan_within(domain, problem, &options, &limit.with_cancel(cancel))
        })?;
        let p = result.map_err(|e| plan_error(py, e, (domain_path, problem_path)))?;
        Ok((
            p.steps.into_iter().map(|s| (s.action, s.args)).collect(),
            p.search.to_owned(),
            p.stats.expanded,
            p.stats.evaluated,
            p.stats.generated,
            p.facts,
            p.operators,
            p.ground_seconds,
            p.search_seconds,
        ))
    })
}

/// A parsed domain and problem.
type Task = (nsil_plan::pddl::Domain, nsil_plan::pddl::Problem);

/// Parses a domain and a problem within `limit` (on a worker thread: no Python here).
fn parse_task_within(domain: &str, problem: &str, limit: &Limit) -> Result<Task, ParseError> {
    let d = nsil_plan::parse::parse_domain_within(domain, limit)?;
    let p = nsil_plan::parse::parse_problem_within(problem, &d, limit)?;
    Ok((d, p))
}

/// The exception for a failed parse: `PddlError` naming the right file, or
/// `PlanningTimeout` (stage "parsing") when `limit` expired first.
fn parse_failure(
    py: Python<'_>,
    e: ParseError,
    paths: (Option<&str>, Option<&str>),
    limit: &Limit,
) -> PyErr {
    match e {
        ParseError::Pddl(e) => plan_error(py, e.into(), paths),
        ParseError::Expired => plan_error(
            py,
            nsil_plan::PlanError::Timeout {
                seconds: limit.seconds(),
                stage: "parsing",
                stats: Default::default(),
            },
            paths,
        ),
    }
}

/// Why `state_graph` gave no graph.
enum NoSpace {
    Parse(ParseError),
    Space(nsil_plan::StateSpaceError),
}

/// Why `validate` found no valid plan.
enum NotValid {
    Parse(ParseError),
    Syntax(nsil_plan::PlanSyntaxError),
    Invalid(nsil_plan::Invalid),
}

/// Checks a plan (IPC text); returns its length or raises `nsil.errors.InvalidPlan`.
/// Malformed plan text raises `InputError` naming `plan_path` (or `<plan>`), line and column.
#[pyfunction]
#[pyo3(signature = (domain, problem, plan, domain_path=None, problem_path=None, plan_path=None))]
fn validate(
    py: Python<'_>,
    domain: &str,
    problem: &str,
    plan: &str,
    domain_path: Option<&str>,
    problem_path: Option<&str>,
    plan_path: Option<&str>,
) -> PyResult<usize> {
    guard(|| {
        let outcome = interruptible(py, |cancel| {
            let limit = Limit::none().with_cancel(cancel);
            let (d, p) = parse_task_within(domain, problem, &limit).map_err(NotValid::Parse)?;
            let steps = nsil_plan::parse_plan(plan).map_err(NotValid::Syntax)?;
            nsil_plan::validate(&d, &p, &steps).map_err(NotValid::Invalid)
        })?;
        outcome.map_err(|e| match e {
            NotValid::Parse(e) => parse_failure(py, e, (domain_path, problem_path), &Limit::none()),
            NotValid::Syntax(e) => {
                let kwargs = PyDict::new(py);
                let _ = kwargs.set_item("path", plan_path.unwrap_or("<plan>"));
                let _ = kwargs.set_item("line", e.pos.line);
                let _ = kwargs.set_item("column", e.pos.column);
                nsil_error(py, "InputError", &e.reason, Some(&kwargs))
            }
            NotValid::Invalid(e) => {
                let kwargs = PyDict::new(py);
                let _ = kwargs.set_item("step", e.step);
                let _ = kwargs.set_item("reason", &e.reason);
                nsil_error(py, "InvalidPlan", &e.to_string(), Some(&kwargs))
            }
        })
    })
}

/// The reachable state graph of a task: nodes `s0` (initial), `s1`, ... in breadth-first
/// order with attributes `atoms` (true fluent atoms), `init` and `goal`; one edge per
/// applicable ground action, labelled with the action's name, attribute `args`; graph
/// attribute `statics`. Raises `PddlError` for bad input, `GraphError` past `max_states`,
/// `PlanningTimeout` after `timeout` seconds (parsing included). Interruptible (Ctrl-C).
#[pyfunction]
#[pyo3(signature = (domain, problem, max_states, domain_path=None, problem_path=None, timeout=None))]
fn state_graph(
    py: Python<'_>,
    domain: &str,
    problem: &str,
    max_states: usize,
    domain_path: Option<&str>,
    problem_path: Option<&str>,
    timeout: Option<&Bound<'_, PyAny>>,
) -> PyResult<PyGraph> {
    guard(|| {
        let limit = limit_for(py, timeout, Instant::now())?;
        let paths = (domain_path, problem_path);
        let outcome = interruptible(py, |cancel| {
            let limit = limit.clone().with_cancel(cancel);
            let (d, p) = parse_task_within(domain, problem, &limit).map_err(NoSpace::Parse)?;
            nsil_plan::state_space(&d, &p, max_states, &limit)
                .map(space_graph)
                .map_err(NoSpace::Space)
        })?;
        let inner = outcome.map_err(|e| match e {
            NoSpace::Parse(parse) => parse_failure(py, parse, paths, &limit),
            NoSpace::Space(e @ nsil_plan::StateSpaceError::Timeout) => {
                let kwargs = PyDict::new(py);
                let _ = kwargs.set_item("seconds", limit.seconds());
                let _ = kwargs.set_item("stage", "state graph");
                nsil_error(py, "PlanningTimeout", &e.to_string(), Some(&kwargs))
            }
            NoSpace::Space(other) => nsil_error(py, "GraphError", &other.to_string(), None),
        })?;
        Ok(PyGraph { inner })
    })
}

fn space_graph(space: nsil_plan::StateSpace) -> LabelledGraph {
    use serde_json::Value;
    let strings = |v: Vec<String>| Value::Array(v.into_iter().map(Value::String).collect());
    let mut g = LabelledGraph::new();
    g.attrs.insert("statics".into(), strings(space.statics));
    let mut goal = vec![false; space.states.len()];
    for &s in &space.goal_states {
        goal[s] = true;
    }
    for (i, atoms) in space.states.into_iter().enumerate() {
        let mut a = Attrs::new();
        a.insert("atoms".into(), strings(atoms));
        a.insert("init".into(), Value::Bool(i == 0));
        a.insert("goal".into(), Value::Bool(goal[i]));
        g.add_node_with(format!("s{i}"), a)
            .expect("state ids are distinct");
    }
    for t in space.transitions {
        let mut a = Attrs::new();
        a.insert("args".into(), strings(t.args));
        g.add_edge_with(NodeIndex::new(t.from), NodeIndex::new(t.to), &t.action, a);
    }
    g
}

/// PDDL text of generated benchmark tasks: `family` is hanoi, blocksworld or gripper;
/// returns (domain, problem).
#[pyfunction]
#[pyo3(signature = (family, size, seed=0))]
fn benchmark_task(family: &str, size: usize, seed: u64) -> PyResult<(String, String)> {
    guard(|| {
        use nsil_plan::benchmarks::*;
        Ok(match family {
            "hanoi" => (HANOI_DOMAIN.to_owned(), hanoi_problem(size)),
            "blocksworld" => (
                BLOCKSWORLD_DOMAIN.to_owned(),
                blocksworld_problem(size, seed),
            ),
            "gripper" => (GRIPPER_DOMAIN.to_owned(), gripper_problem(size)),
            other => {
                return Err(Python::attach(|py| {
                    input_error(
                        py,
                        &format!(
                            "unknown benchmark family {other:?} (hanoi, blocksworld, gripper)"
                        ),
                    )
                }))
            }
        })
    })
}

/// Panics on purpose (on a worker thread with `in_worker`), so tests can check that a panic
/// becomes `nsil.errors.InternalError` and prints nothing.
#[pyfunction]
#[pyo3(signature = (in_worker=false))]
fn _panic_for_test(py: Python<'_>, in_worker: bool) -> PyResult<()> {
    guard(|| {
        if in_worker {
            interruptible(py, |_| -> () {
                panic!("deliberate panic in a worker for testing")
            })
        } else {
            panic!("deliberate panic for testing")
        }
    })
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    install_quiet_panic_hook();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<PyGraph>()?;
    m.add_function(wrap_pyfunction!(minimise, m)?)?;
    m.add_function(wrap_pyfunction!(is_minimal, m)?)?;
    m.add_function(wrap_pyfunction!(bisimilar, m)?)?;
    m.add_function(wrap_pyfunction!(isomorphism, m)?)?;
    m.add_function(wrap_pyfunction!(random_graph, m)?)?;
    m.add_function(wrap_pyfunction!(replicated_graph, m)?)?;
    m.add_function(wrap_pyfunction!(plan, m)?)?;
    m.add_function(wrap_pyfunction!(validate, m)?)?;
    m.add_function(wrap_pyfunction!(benchmark_task, m)?)?;
    m.add_function(wrap_pyfunction!(state_graph, m)?)?;
    m.add_function(wrap_pyfunction!(_panic_for_test, m)?)?;
    Ok(())
}
