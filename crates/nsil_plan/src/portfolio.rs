//! The default search: FF's stages (hill-climbing, then greedy best-first search) and blind
//! breadth-first search race on two threads, and the one that concludes with less work wins.
//!
//! Why two: FF's hill-climbing finds long blocksworld plans with a few thousand evaluations,
//! where the reachable space is astronomically large; on Towers of Hanoi it evaluates about
//! 1.3 * 3^(n-1) states on plateaus (about 12 us each), while breadth-first search expands
//! all 3^n states at well under a microsecond each and returns a shortest plan.
//!
//! The outcome does not depend on timing. Work is counted, not timed, in units of about a
//! tenth of a microsecond: a heuristic evaluation counts by the task's size
//! ([`evaluation_work`](crate::search::evaluation_work)), a state breadth-first search
//! generates by its words ([`generation_work`](crate::search::generation_work)). The member whose conclusion (a plan, or a proof that there is none)
//! took less work wins, FF's on a tie. A member is stopped only once its work has passed
//! the other's finished work, so it could not have concluded with less: the same task gets
//! the same plan on any machine, and takes about the winner's time on two cores.
//! FF's search runs alone for its first [`HEAD_START`] units, which settles most tasks
//! before a second thread starts.
//! Breadth-first search keeps at most [`crate::Options::max_states`] states; where it gives
//! up, FF's search goes on alone.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::time::Duration;

use crate::limit::Limit;
use crate::planner::{heuristic_search, Concluded, Failure, PlanError, SearchMode};
use crate::search::bfs::{self, Stopped};
use crate::search::{Engine, HeuristicKind, Stats};
use crate::task::Task;

/// How a member's run ended.
enum End {
    /// A plan or a proof there is none, after this much work.
    Concluded(Concluded, u64),
    /// It gave up (breadth-first search at its memory bound); the reason.
    GaveUp(String),
    /// The limit expired, or it lost.
    Stopped,
}

/// The work FF's search does alone before breadth-first search joins (about a tenth of a
/// second): most tasks, the small ones an executor plans among them, are done by then, at
/// FF's speed and with FF's plan; breadth-first search's work counts from here.
pub const HEAD_START: u64 = 1 << 20;

/// Why the race returned no conclusion.
pub(crate) enum RaceError {
    /// The caller's limit expired (while preparing or searching).
    Timeout(Stats, &'static str),
    /// Every member gave up.
    Incomplete(String),
}

impl RaceError {
    pub(crate) fn into_error(self, limit: &Limit) -> PlanError {
        match self {
            RaceError::Timeout(stats, stage) => PlanError::Timeout {
                seconds: limit.seconds(),
                stage,
                stats,
            },
            RaceError::Incomplete(why) => PlanError::Incomplete(why),
        }
    }
}

/// One racer's counters: its work so far and the flag that stops it.
#[derive(Default)]
struct Lane {
    work: Arc<AtomicU64>,
    stop: Arc<AtomicBool>,
}

/// Races FF's stages (with `heuristic`) against breadth-first search (keeping at most
/// `max_states` states) on `task`; the conclusion and the work of both.
pub(crate) fn race(
    task: &Task,
    heuristic: HeuristicKind,
    limit: &Limit,
    max_states: usize,
) -> Result<(Concluded, Stats), RaceError> {
    let lanes: [Lane; 2] = Default::default();
    let done: Mutex<[Option<(End, Stats)>; 2]> = Mutex::new([None, None]);
    let bell = Condvar::new();
    let finish = |k: usize, end: End, stats: Stats| {
        done.lock().expect("no member panics holding it")[k] = Some((end, stats));
        bell.notify_all();
    };
    // Breadth-first search takes one core; FF's batches the others.
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    std::thread::scope(|scope| {
        scope.spawn(|| {
            let mine = limit.clone().with_cancel(lanes[0].stop.clone());
            let Ok(mut engine) = Engine::with_threads(task, heuristic, &mine, cores - 1) else {
                return finish(0, End::Stopped, Stats::default());
            };
            engine.publish_work(lanes[0].work.clone());
            let end = match heuristic_search(&mut engine, SearchMode::Ff) {
                Ok(c) => End::Concluded(c, engine.work()),
                Err(Failure::Timeout) => End::Stopped,
                Err(Failure::Incomplete(why)) => End::GaveUp(why),
            };
            finish(0, end, engine.stats);
        });
        let breadth_first = || {
            let mine = limit.clone().with_cancel(lanes[1].stop.clone());
            let mut stats = Stats::default();
            let end = match bfs::search(task, &mine, max_states, &mut stats, Some(&lanes[1].work)) {
                Ok(outcome) => End::Concluded(
                    Concluded::of(outcome, "bfs"),
                    HEAD_START + bfs::work(task, &stats),
                ),
                Err(Stopped::Timeout(_)) => End::Stopped,
                Err(Stopped::Full { states }) => End::GaveUp(bfs::gave_up(states)),
            };
            finish(1, end, stats);
        };
        let work = |k: usize| lanes[k].work.load(Ordering::Relaxed) + [0, HEAD_START][k];
        let mut state = done.lock().expect("no member panics holding it");
        let mut started = false;
        loop {
            if !started {
                // FF's search done within its head start (or the limit expired): nothing to
                // race. Done past it (between two looks of the referee), breadth-first
                // search still gets its turn, up to FF's work, as if it had started in time.
                let within = match &state[0] {
                    Some((End::Concluded(_, w), _)) => Some(*w <= HEAD_START),
                    Some((End::Stopped, _)) => Some(true),
                    Some((End::GaveUp(_), _)) => Some(false),
                    None => None,
                };
                if within == Some(true) {
                    state[1] = Some((End::Stopped, Stats::default()));
                    break;
                }
                if within.is_some() || work(0) >= HEAD_START {
                    started = true;
                    scope.spawn(breadth_first);
                }
            } else if state.iter().all(Option::is_some) {
                break;
            }
            // The referee: stops a member once its work passed the other's conclusion.
            for (x, y) in [(0, 1), (1, 0)] {
                if let Some((End::Concluded(_, w), _)) = &state[x] {
                    if started && state[y].is_none() && work(y) >= *w {
                        lanes[y].stop.store(true, Ordering::Relaxed);
                    }
                }
            }
            state = bell
                .wait_timeout(state, Duration::from_millis(2))
                .expect("no member panics holding it")
                .0;
        }
    });
    let [ff, breadth] = done.into_inner().expect("no member panics holding it");
    let (ff, breadth) = (ff.expect("finished"), breadth.expect("finished"));
    let mut both = ff.1;
    both += breadth.1;
    let ff_first = match (&ff.0, &breadth.0) {
        (End::Concluded(_, a), End::Concluded(_, b)) => a <= b,
        (End::Concluded(..), _) => true,
        _ => false,
    };
    let (first, second) = if ff_first {
        (ff, breadth)
    } else {
        (breadth, ff)
    };
    match (first, second) {
        // The winner's work alone: the loser's depends on when it was stopped.
        ((End::Concluded(c, _), stats), _) => Ok((c, stats)),
        _ if limit.expired() => Err(RaceError::Timeout(both, "search")),
        ((a, _), (b, _)) => {
            let why = [a, b]
                .into_iter()
                .filter_map(|e| match e {
                    End::GaveUp(why) => Some(why),
                    _ => None,
                })
                .collect::<Vec<_>>()
                .join("; ");
            Err(RaceError::Incomplete(why))
        }
    }
}
