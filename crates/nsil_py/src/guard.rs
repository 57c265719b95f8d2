//! Panics and interrupts at the boundary: a quiet panic hook, [`guard`] (a panic becomes
//! `nsil.errors.InternalError`), [`interruptible`] (long work on a worker thread while this
//! one checks Python's signals) and [`limit_for`] (the one conversion of a timeout).

use std::any::Any;
use std::cell::RefCell;
use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use nsil_plan::Limit;
use pyo3::exceptions::PyOSError;
use pyo3::prelude::*;

use crate::errors::{input_error, nsil_error};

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
pub(crate) fn install_quiet_panic_hook() {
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
pub(crate) fn guard<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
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
pub(crate) fn interruptible<T: Send>(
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
pub(crate) fn limit_for(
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
