//! How long a computation may run: a deadline, a cancel flag another thread may raise (the
//! Python bindings raise it on Ctrl-C), both or neither. Every stage of planning (grounding,
//! building the task, search, state-space enumeration) asks [`Limit::expired`] as it goes, so
//! one limit bounds the whole call rather than each stage separately.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// A time limit and/or a cancel flag. The default is no limit.
#[derive(Clone, Debug, Default)]
pub struct Limit {
    deadline: Option<Instant>,
    timeout: Option<Duration>,
    cancel: Vec<Arc<AtomicBool>>,
}

impl Limit {
    /// No limit: [`Limit::expired`] is always false.
    pub fn none() -> Self {
        Limit::default()
    }

    /// Expires `timeout` after `start`. No timeout, or one so large that the deadline cannot
    /// be represented (`Duration::MAX`, centuries), is no limit: checked arithmetic, never
    /// a panic.
    pub fn after(start: Instant, timeout: Option<Duration>) -> Self {
        let deadline = timeout.and_then(|t| start.checked_add(t));
        Limit {
            deadline,
            timeout: deadline.and(timeout),
            cancel: Vec::new(),
        }
    }

    /// The same limit, also expiring once `flag` is set (besides any flag it had: a
    /// portfolio member stops when the caller cancels or when it has lost the race).
    pub fn with_cancel(mut self, flag: Arc<AtomicBool>) -> Self {
        self.cancel.push(flag);
        self
    }

    /// The deadline, if there is one.
    pub fn deadline(&self) -> Option<Instant> {
        self.deadline
    }

    /// The time limit in seconds, for messages (infinite when there is none).
    pub fn seconds(&self) -> f64 {
        self.timeout.map_or(f64::INFINITY, |t| t.as_secs_f64())
    }

    /// Whether a cancel flag was raised.
    pub fn cancelled(&self) -> bool {
        self.cancel.iter().any(|c| c.load(Ordering::Relaxed))
    }

    /// Whether the computation must stop now: the flag is raised or the deadline passed.
    /// Costs one atomic load and one clock read; loops whose steps are cheaper than that ask
    /// through a [`Ticker`].
    #[inline]
    pub fn expired(&self) -> bool {
        self.cancelled() || self.deadline.is_some_and(|d| Instant::now() >= d)
    }

    /// The same limit, expiring already once `fraction` of the time left has passed: for an
    /// optional step (the goal agenda's analysis) that must leave the search the rest.
    /// Without a deadline it is the same limit.
    pub fn share(&self, fraction: f64) -> Self {
        let mut l = self.clone();
        if let Some(d) = self.deadline {
            let now = Instant::now();
            let left = d.saturating_duration_since(now);
            l.deadline = Some(now + left.mul_f64(fraction.clamp(0.0, 1.0)));
        }
        l
    }

    /// A [`Ticker`] over this limit.
    pub fn ticker(&self) -> Ticker<'_> {
        Ticker {
            limit: self,
            count: 0,
        }
    }
}

/// Asks a [`Limit`] every [`Ticker::STRIDE`]-th step, for loops of steps costing a few
/// nanoseconds each (grounding visits bindings by the billion).
pub struct Ticker<'a> {
    limit: &'a Limit,
    count: u32,
}

impl Ticker<'_> {
    /// Steps between two checks of the limit.
    pub const STRIDE: u32 = 1024;

    /// Counts one step; true when the limit has expired (checked every `STRIDE` steps).
    #[inline]
    pub fn tick(&mut self) -> bool {
        self.count += 1;
        if self.count < Self::STRIDE {
            return false;
        }
        self.count = 0;
        self.limit.expired()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unrepresentable_deadlines_are_no_limit() {
        let l = Limit::after(Instant::now(), Some(Duration::MAX));
        assert_eq!(l.deadline(), None);
        assert!(!l.expired());
        assert!(l.seconds().is_infinite());
    }

    #[test]
    fn zero_timeout_expires_at_once_and_cancel_is_seen() {
        let l = Limit::after(Instant::now(), Some(Duration::ZERO));
        assert!(l.expired());
        assert_eq!(l.seconds(), 0.0);
        let flag = Arc::new(AtomicBool::new(false));
        let l = Limit::none().with_cancel(flag.clone());
        assert!(!l.expired());
        flag.store(true, Ordering::Relaxed);
        assert!(l.expired() && l.cancelled());
    }

    #[test]
    fn a_share_ends_before_the_limit_and_keeps_its_flags() {
        let flag = Arc::new(AtomicBool::new(false));
        let l =
            Limit::after(Instant::now(), Some(Duration::from_secs(100))).with_cancel(flag.clone());
        let s = l.share(0.5);
        let (d, ds) = (l.deadline().unwrap(), s.deadline().unwrap());
        assert!(ds < d && d - ds > Duration::from_secs(49), "{d:?} {ds:?}");
        assert!(!s.expired());
        flag.store(true, Ordering::Relaxed);
        assert!(s.expired());
        assert!(Limit::none().share(0.5).deadline().is_none());
        assert!(Limit::after(Instant::now(), Some(Duration::ZERO))
            .share(0.5)
            .expired());
    }

    #[test]
    fn ticker_checks_every_stride_steps() {
        let l = Limit::after(Instant::now(), Some(Duration::ZERO));
        let mut t = l.ticker();
        let first = (1..=Ticker::STRIDE).find(|_| t.tick());
        assert_eq!(first, Some(Ticker::STRIDE));
    }
}
