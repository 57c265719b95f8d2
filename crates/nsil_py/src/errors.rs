//! Rust errors as exceptions of `nsil.errors` (built by name, with the keyword arguments
//! that say where: file, line, column, stage, seconds).

use nsil_graph::error::{FormatError, GraphError, ReadError};
use pyo3::exceptions::{PyFileNotFoundError, PyOSError, PyPermissionError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// `nsil.errors.InputError` with a plain message (no file involved).
pub(crate) fn input_error(py: Python<'_>, message: &str) -> PyErr {
    nsil_error(py, "InputError", message, None)
}

/// `nsil.errors.TimeLimitExceeded` for `stage`, which ran out of its `seconds`.
pub(crate) fn time_limit_error(py: Python<'_>, seconds: f64, stage: &str) -> PyErr {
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
pub(crate) fn nsil_error(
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

pub(crate) fn format_error(py: Python<'_>, e: &FormatError) -> PyErr {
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

pub(crate) fn graph_error(py: Python<'_>, e: &GraphError) -> PyErr {
    nsil_error(py, "GraphError", &e.to_string(), None)
}

pub(crate) fn io_error(e: &std::io::Error, path: &std::path::Path) -> PyErr {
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

pub(crate) fn read_error(py: Python<'_>, e: &ReadError) -> PyErr {
    match e {
        ReadError::Io { path, source } => io_error(source, path),
        ReadError::Format(f) => format_error(py, f),
    }
}

pub(crate) fn pddl_error(py: Python<'_>, e: &nsil_plan::PddlError) -> PyErr {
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

pub(crate) fn plan_error(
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
