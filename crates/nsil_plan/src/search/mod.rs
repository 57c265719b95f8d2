//! Search over the grounded task: [`ehc`] (FF's enforced hill-climbing over helpful actions),
//! [`gbfs`] (complete greedy best-first search) and [`astar`] (optimal plans). [`Engine`]
//! holds what they share: the task index, the heuristic evaluator, successor generation and
//! the statistics.

pub mod astar;
pub mod bfs;
pub mod ehc;
pub mod gbfs;
pub mod successors;
pub mod symmetry;

use crate::heuristic::add::AddHeuristic;
use crate::heuristic::ff::FfHeuristic;
use crate::heuristic::lmcut::LmCutHeuristic;
use crate::heuristic::max::MaxHeuristic;
use crate::heuristic::{Index, Value};
use crate::limit::Limit;
use crate::state;
use crate::task::Task;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use successors::Successors;

/// One thread's share of a batch: value slots, helpful-action lists, states.
type Job<'a> = (
    ((&'a mut [Value], &'a mut [Vec<u32>]), &'a [u64]),
    Option<&'a [u32]>,
);

/// Batches of at least this many states are evaluated on several threads.
const PARALLEL_BATCH: usize = 16;

/// At most this many threads evaluate a batch.
const MAX_THREADS: usize = 8;

/// What one heuristic evaluation counts for, in expansions of blind search: the exchange
/// rate of a portfolio's race (an h_FF evaluation costs about ten times an expansion of
/// breadth-first search on Hanoi and blocksworld). See [`Engine::work`].
pub const EVALUATION_WORK: u64 = 10;

/// Which heuristic guides the search.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HeuristicKind {
    /// FF's relaxed-plan heuristic (with helpful actions).
    Ff,
    /// The additive heuristic (no helpful actions: every applicable operator counts).
    Add,
    /// h_max, the most expensive goal in the relaxation (admissible; no helpful actions).
    Max,
    /// LM-cut, a sum of disjunctive action landmarks (admissible; no helpful actions).
    LmCut,
}

impl HeuristicKind {
    /// Whether the heuristic never overestimates, as optimal search needs.
    pub fn admissible(self) -> bool {
        matches!(self, HeuristicKind::Max | HeuristicKind::LmCut)
    }

    /// Whether the heuristic reports helpful actions (the others count every applicable
    /// operator as helpful).
    fn helpful(self) -> bool {
        self == HeuristicKind::Ff
    }
}

/// Counters of the work a search did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// States whose successors were generated.
    pub expanded: u64,
    /// Heuristic evaluations.
    pub evaluated: u64,
    /// Successor states generated (duplicates included).
    pub generated: u64,
}

/// Outcome of a complete search ([`gbfs`] or [`astar`]).
pub enum Outcome {
    /// A plan (operator indices); optimal from [`astar`].
    Plan(Vec<u32>),
    /// The reachable state space was exhausted without reaching the goal.
    Exhausted {
        /// Distinct states seen.
        states: usize,
    },
    /// The initial state is a dead end for the heuristic (relaxed goal unreachable).
    DeadEnd,
}

/// The limit expired (deadline passed or cancelled).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Timeout;

enum Evaluator {
    Ff(Box<FfHeuristic>),
    Add(Box<AddHeuristic>),
    Max(Box<MaxHeuristic>),
    LmCut(Box<LmCutHeuristic>),
}

impl Evaluator {
    /// The value of `s`; h_FF also fills `helpful` and applies added-goal deletion when
    /// given `reached_by`. The others leave `helpful` alone.
    fn eval(
        &mut self,
        task: &Task,
        index: &Index,
        s: &[u64],
        helpful: Option<&mut Vec<u32>>,
        reached_by: Option<u32>,
    ) -> Value {
        match self {
            Evaluator::Ff(h) => h.eval(task, index, s, helpful, reached_by),
            Evaluator::Add(h) => h.eval(task, index, s),
            Evaluator::Max(h) => h.eval(task, index, s),
            Evaluator::LmCut(h) => h.eval(task, index, s),
        }
    }
}

/// Shared search machinery for one task.
pub struct Engine<'t> {
    /// The task.
    pub task: &'t Task,
    index: Index,
    eval: Evaluator,
    /// Extra evaluators for [`Engine::evaluate_batch`]'s worker threads.
    workers: Vec<Evaluator>,
    heuristic: HeuristicKind,
    successors: Successors,
    goal_mask: Vec<u64>,
    /// Work done so far.
    pub stats: Stats,
    limit: Limit,
    /// Kept up to date with [`Engine::work`], for a portfolio's referee.
    published: Option<Arc<AtomicU64>>,
}

impl<'t> Engine<'t> {
    /// Prepares search on `task`; every search on it stops once `limit` expires, and so
    /// does the preparation (linear in the task, but millions of operators take a while).
    /// Batches are evaluated on every core (up to 8).
    pub fn new(task: &'t Task, heuristic: HeuristicKind, limit: &Limit) -> Result<Self, Timeout> {
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        Self::with_threads(task, heuristic, limit, cores)
    }

    /// As [`Engine::new`], evaluating batches on at most `threads` threads.
    pub fn with_threads(
        task: &'t Task,
        heuristic: HeuristicKind,
        limit: &Limit,
        threads: usize,
    ) -> Result<Self, Timeout> {
        let index = Index::within(task, limit).ok_or(Timeout)?;
        let make = || match heuristic {
            HeuristicKind::Ff => Evaluator::Ff(Box::new(FfHeuristic::new(task))),
            HeuristicKind::Add => Evaluator::Add(Box::new(AddHeuristic::new(task))),
            HeuristicKind::Max => Evaluator::Max(Box::new(MaxHeuristic::new(task))),
            HeuristicKind::LmCut => Evaluator::LmCut(Box::new(LmCutHeuristic::new(task))),
        };
        let eval = make();
        let threads = threads.clamp(1, MAX_THREADS);
        let mut workers = Vec::with_capacity(threads);
        for _ in 1..threads {
            if limit.expired() {
                return Err(Timeout);
            }
            workers.push(make());
        }
        Ok(Engine {
            task,
            index,
            eval,
            workers,
            heuristic,
            successors: Successors::new(task),
            goal_mask: state::from_facts(task.words(), &task.goal),
            stats: Stats::default(),
            limit: limit.clone(),
            published: None,
        })
    }

    /// The work done so far in expansions of blind search: evaluations times
    /// [`EVALUATION_WORK`] plus expansions. Deterministic for a given task and search.
    pub fn work(&self) -> u64 {
        self.stats.evaluated * EVALUATION_WORK + self.stats.expanded
    }

    /// Keeps `to` up to date with [`Engine::work`] (at every evaluation or batch).
    pub fn publish_work(&mut self, to: Arc<AtomicU64>) {
        self.published = Some(to);
    }

    fn publish(&self) {
        if let Some(w) = &self.published {
            w.store(self.work(), Ordering::Relaxed);
        }
    }

    /// The initial state.
    pub fn initial(&self) -> Vec<u64> {
        state::from_facts(self.task.words(), &self.task.init)
    }

    /// Whether `s` satisfies the goal.
    pub fn is_goal(&self, s: &[u64]) -> bool {
        s.iter().zip(&self.goal_mask).all(|(w, m)| w & m == *m)
    }

    /// The limit searches on this engine stop at.
    pub fn limit(&self) -> &Limit {
        &self.limit
    }

    /// Evaluates `s`; `helpful` receives the helpful actions (all applicable operators when
    /// the heuristic has no notion of helpfulness). Fails once the limit has expired (asked
    /// before every evaluation: one costs far more than the clock).
    pub fn evaluate(
        &mut self,
        s: &[u64],
        helpful: Option<&mut Vec<u32>>,
    ) -> Result<Value, Timeout> {
        self.stats.evaluated += 1;
        self.publish();
        if self.limit.expired() {
            return Err(Timeout);
        }
        if self.heuristic.helpful() {
            return Ok(self.eval.eval(self.task, &self.index, s, helpful, None));
        }
        let v = self.eval.eval(self.task, &self.index, s, None, None);
        if let Some(out) = helpful {
            let mut ops = Vec::new();
            self.applicable(s, &mut ops);
            *out = ops;
        }
        Ok(v)
    }

    /// Evaluates `count` states stored back to back in `states`, in parallel when there are
    /// enough of them, writing each value and helpful-action list into the first `count`
    /// slots of `values` and `helpful` (all applicable operators
    /// for heuristics without helpful actions) in order. Results do not depend on the number
    /// of threads. With `reached_by` (the operator that produced each state), h_FF applies
    /// added-goal deletion (see [`FfHeuristic::eval`]).
    pub fn evaluate_batch(
        &mut self,
        states: &[u64],
        count: usize,
        reached_by: Option<&[u32]>,
        values: &mut [Value],
        helpful: &mut [Vec<u32>],
    ) -> Result<(), Timeout> {
        let w = self.task.words();
        assert!(values.len() >= count && helpful.len() >= count);
        self.stats.evaluated += count as u64;
        self.publish();
        if self.limit.expired() {
            return Err(Timeout);
        }
        let (task, index, limit) = (self.task, &self.index, &self.limit);
        let parts = if count >= PARALLEL_BATCH {
            1 + self.workers.len()
        } else {
            1
        };
        let chunk = count.div_ceil(parts).max(1);
        let mut evaluators: Vec<&mut Evaluator> = std::iter::once(&mut self.eval)
            .chain(self.workers.iter_mut())
            .take(parts)
            .collect();
        let jobs = values[..count]
            .chunks_mut(chunk)
            .zip(helpful[..count].chunks_mut(chunk))
            .zip(states.chunks(chunk * w))
            .zip((0..parts).map(|p| reached_by.map(|r| &r[(p * chunk).min(count)..])))
            .zip(evaluators.iter_mut());
        // Each thread asks the limit before each state and gives up its share once expired.
        let run = |job: Job<'_>, ev: &mut Evaluator| {
            let (((vals, helps), sts), by) = job;
            for (k, ((v, h), s)) in vals
                .iter_mut()
                .zip(helps.iter_mut())
                .zip(sts.chunks(w))
                .enumerate()
            {
                if limit.expired() {
                    return;
                }
                h.clear();
                *v = ev.eval(task, index, s, Some(h), by.map(|b| b[k]));
            }
        };
        if parts == 1 {
            for (job, ev) in jobs {
                run(job, ev);
            }
        } else {
            std::thread::scope(|scope| {
                for (job, ev) in jobs {
                    scope.spawn(move || run(job, ev));
                }
            });
        }
        if self.limit.expired() {
            return Err(Timeout);
        }
        if !self.heuristic.helpful() {
            // No helpful actions: every applicable operator counts.
            for (i, h) in helpful[..count].iter_mut().enumerate() {
                let mut ops = Vec::new();
                self.applicable(&states[i * w..(i + 1) * w], &mut ops);
                *h = ops;
            }
        }
        Ok(())
    }

    /// The operators applicable in `s`.
    pub fn applicable(&mut self, s: &[u64], out: &mut Vec<u32>) {
        self.successors.applicable(self.task, s, out);
    }

    /// The successor of `s` by operator `o`, written into `out`.
    pub fn apply(&self, s: &[u64], o: u32, out: &mut Vec<u64>) {
        successors::apply(self.task, s, o, out);
    }
}

/// Follows parent links from `id` back to the root (id 0): the operators in order.
pub(crate) fn path(parents: &[(u32, u32)], mut id: u32) -> Vec<u32> {
    let mut ops = Vec::new();
    while id != 0 {
        let (p, o) = parents[id as usize];
        ops.push(o);
        id = p;
    }
    ops.reverse();
    ops
}
