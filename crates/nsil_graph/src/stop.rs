//! Giving up long computations early.
//!
//! The `_within` variants of long computations ([`crate::iso::isomorphism_within`],
//! [`crate::bisim::minimise_within`]) take `stop: &dyn Fn() -> bool`, call it every few
//! thousand steps, and give up with [`Stopped`] once it returns true. What stopping means is
//! the caller's business: a deadline, a flag raised on Ctrl-C, both. The plain variants never
//! stop.

/// The computation gave up because its `stop` callback said so.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("stopped before finishing")]
pub struct Stopped;

/// A `stop` callback that never stops.
pub fn never() -> bool {
    false
}

/// Calls `stop` every [`Throttle::STRIDE`] units of work, so loops of cheap steps can ask
/// often without paying for each call.
pub(crate) struct Throttle<'a> {
    stop: &'a dyn Fn() -> bool,
    work: usize,
}

impl<'a> Throttle<'a> {
    /// Units of work between two calls of `stop`.
    pub const STRIDE: usize = 4096;

    pub fn new(stop: &'a dyn Fn() -> bool) -> Self {
        Throttle { stop, work: 0 }
    }

    /// Counts `units` of work; `Err(Stopped)` when `stop`, asked once the stride is used up,
    /// says to stop.
    #[inline]
    pub fn work(&mut self, units: usize) -> Result<(), Stopped> {
        self.work += units;
        if self.work < Self::STRIDE {
            return Ok(());
        }
        self.work = 0;
        if (self.stop)() {
            Err(Stopped)
        } else {
            Ok(())
        }
    }
}
