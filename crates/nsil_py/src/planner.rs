//! Planning, validation and state graphs of PDDL tasks (`nsil_plan`).

use std::time::Instant;

use nsil_graph::{Attrs, LabelledGraph, NodeIndex};
use nsil_plan::parse::ParseError;
use nsil_plan::Limit;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::{input_error, nsil_error, plan_error};
use crate::graph::PyGraph;
use crate::guard::{guard, interruptible, limit_for};

/// The result of `plan` (read-only fields; `nsil.planning.Plan` wraps it).
#[pyclass(name = "PlanResult", module = "nsil._core", frozen, get_all)]
pub(crate) struct PlanResult {
    /// The plan's actions: name and arguments each.
    steps: Vec<(String, Vec<String>)>,
    /// The search that found it (hill-climbing, best-first, A*).
    search: String,
    /// States expanded.
    expanded: u64,
    /// Heuristic evaluations.
    evaluated: u64,
    /// States generated.
    generated: u64,
    /// Ground facts of the task.
    facts: usize,
    /// Ground operators of the task.
    operators: usize,
    /// Seconds spent parsing and grounding.
    ground_seconds: f64,
    /// Seconds spent searching.
    search_seconds: f64,
}

/// Plans; returns a [`PlanResult`]. `timeout` bounds the whole call, parsing included.
/// Interruptible (Ctrl-C).
#[pyfunction]
#[pyo3(signature = (domain, problem, domain_path=None, problem_path=None, search="portfolio", heuristic=None, timeout=None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn plan(
    py: Python<'_>,
    domain: &str,
    problem: &str,
    domain_path: Option<&str>,
    problem_path: Option<&str>,
    search: &str,
    heuristic: Option<&str>,
    timeout: Option<&Bound<'_, PyAny>>,
) -> PyResult<PlanResult> {
    guard(|| {
        let start = Instant::now();
        let search = match search {
            "ff" => nsil_plan::SearchMode::Ff,
            "ehc" => nsil_plan::SearchMode::Ehc,
            "gbfs" => nsil_plan::SearchMode::Gbfs,
            "optimal" => nsil_plan::SearchMode::Optimal,
            "bfs" => nsil_plan::SearchMode::Bfs,
            "portfolio" => nsil_plan::SearchMode::Portfolio,
            other => {
                return Err(input_error(
                    py,
                    &format!(
                        "search must be \"portfolio\", \"ff\", \"ehc\", \"gbfs\", \"bfs\" or \"optimal\", not {other:?}"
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
            max_states: None,
        };
        let result = interruptible(py, move |cancel| {
            nsil_plan::plan_within(domain, problem, &options, &limit.with_cancel(cancel))
        })?;
        let p = result.map_err(|e| plan_error(py, e, (domain_path, problem_path)))?;
        Ok(PlanResult {
            steps: p.steps.into_iter().map(|s| (s.action, s.args)).collect(),
            search: p.search.to_owned(),
            expanded: p.stats.expanded,
            evaluated: p.stats.evaluated,
            generated: p.stats.generated,
            facts: p.facts,
            operators: p.operators,
            ground_seconds: p.ground_seconds,
            search_seconds: p.search_seconds,
        })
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
pub(crate) fn validate(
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
pub(crate) fn state_graph(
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
pub(crate) fn benchmark_task(family: &str, size: usize, seed: u64) -> PyResult<(String, String)> {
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
