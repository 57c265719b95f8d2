//! Blind breadth-first search: every state reachable in k steps before any in k + 1, no
//! heuristic. Plans are shortest. It costs the whole reachable space in the worst case, but
//! an expansion costs a fraction of a microsecond, where a heuristic evaluation costs
//! tens: on tasks whose reachable space is small next to what hill-climbing's plateaus cost
//! (Towers of Hanoi: 3^n states, where FF's hill-climbing evaluates about 1.3 * 3^(n-1)
//! states) it is the faster search, and the portfolio ([`crate::planner`]) races it against
//! FF's.
//!
//! The registry's insertion order is the breadth-first order, so it is also the queue. The
//! goal is tested when a state is generated (with unit costs the first goal generated is a
//! shortest one). Where the task has symmetries ([`super::symmetry`]), only one state of
//! each orbit is kept (half the states on Hanoi), and the plan is mapped back to the
//! task's own objects at the end.

use std::sync::atomic::{AtomicU64, Ordering};

use super::successors::{apply, Successors};
use super::symmetry::Symmetries;
use super::{generation_work, path, Outcome, Stats, Timeout};
use crate::limit::Limit;
use crate::state::{self, Registry};
use crate::task::Task;

/// Why a breadth-first search stopped without an outcome.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stopped {
    /// The limit expired.
    Timeout(Timeout),
    /// More states than allowed were generated (the search gives up; memory is bounded).
    Full {
        /// The states it held.
        states: usize,
    },
}

/// Why a search that stopped [`Stopped::Full`] at `states` states gave up, for messages.
pub fn gave_up(states: usize) -> String {
    format!("breadth-first search gave up at {states} states (its memory bound)")
}

/// The work of a breadth-first search of `task` that did `stats`, in the units of a
/// portfolio's race: [`generation_work`] per generated state.
pub fn work(task: &Task, stats: &Stats) -> u64 {
    stats.generated * generation_work(task)
}

/// Searches breadth-first from the initial state, keeping at most `max_states` states.
/// `stats` counts the work; `work`, if given, is kept up to date with [`work`] (for a
/// portfolio's referee), every 1,024 expansions.
pub fn search(
    task: &Task,
    limit: &Limit,
    max_states: usize,
    stats: &mut Stats,
    published: Option<&AtomicU64>,
) -> Result<Outcome, Stopped> {
    let words = task.words();
    let goal = state::from_facts(words, &task.goal);
    let is_goal = |s: &[u64]| state::covers(s, &goal);
    let init = state::from_facts(words, &task.init);
    if is_goal(&init) {
        return Ok(Outcome::Plan(Vec::new()));
    }
    let max_states = max_states.min(u32::MAX as usize - 1);
    let symmetries = Symmetries::find(task, limit);
    let (mut facts, mut image) = (Vec::new(), Vec::new());
    // A state's canonical form and the element that maps it there (the identity without
    // symmetries).
    let mut canonical = |s: &[u64], out: &mut Vec<u64>| match &symmetries {
        Some(sym) => sym.canonical(s, out, &mut facts, &mut image),
        None => {
            out.clear();
            out.extend_from_slice(s);
            0
        }
    };
    let mut reg = Registry::new(words);
    let mut first = Vec::with_capacity(words);
    let start = canonical(&init, &mut first);
    reg.insert(&first);
    // Per state: its parent and the operator (in the parent's frame), and the element that
    // mapped the operator's result to the state.
    let mut parents: Vec<(u32, u32)> = vec![(0, u32::MAX)];
    let mut turns: Vec<u8> = vec![start];
    let mut successors = Successors::new(task);
    let (mut ops, mut cur) = (Vec::new(), Vec::with_capacity(words));
    let (mut next, mut canon) = (Vec::new(), Vec::with_capacity(words));
    let mut ticker = limit.ticker();
    let mut id = 0usize;
    while id < reg.len() {
        if ticker.tick() {
            return Err(Stopped::Timeout(Timeout));
        }
        cur.clear();
        cur.extend_from_slice(reg.get(id as u32));
        stats.expanded += 1;
        if let Some(w) = published.filter(|_| stats.expanded % 1024 == 0) {
            w.store(work(task, stats), Ordering::Relaxed);
        }
        successors.applicable(task, &cur, &mut ops);
        for &o in &ops {
            apply(task, &cur, o, &mut next);
            stats.generated += 1;
            let turn = canonical(&next, &mut canon);
            let (sid, new) = reg.insert(&canon);
            if !new {
                continue;
            }
            parents.push((id as u32, o));
            turns.push(turn);
            // The goal maps to itself, so a state is a goal if its canonical form is.
            if is_goal(&canon) {
                let ops = path(&parents, sid);
                return Ok(Outcome::Plan(match &symmetries {
                    Some(sym) => own_objects(sym, &parents, &turns, sid, ops),
                    None => ops,
                }));
            }
            if reg.len() >= max_states {
                return Err(Stopped::Full { states: reg.len() });
            }
        }
        id += 1;
    }
    Ok(Outcome::Exhausted { states: reg.len() })
}

/// The plan `ops` to state `to`, found among canonical forms, in the task's own frame: the
/// real state is the canonical one mapped back by the product of the elements so far
/// (each its own inverse, and they commute), and so is each operator.
fn own_objects(
    sym: &Symmetries,
    parents: &[(u32, u32)],
    turns: &[u8],
    to: u32,
    ops: Vec<u32>,
) -> Vec<u32> {
    let mut chain = Vec::with_capacity(ops.len());
    let mut id = to;
    while id != 0 {
        chain.push(turns[id as usize]);
        id = parents[id as usize].0;
    }
    chain.reverse();
    // frame: the element mapping the real state to the canonical one it is searched as.
    let mut frame = turns[0];
    ops.iter()
        .zip(chain)
        .map(|(&o, turn)| {
            let real = sym.op(frame, o);
            frame ^= turn;
            real
        })
        .collect()
}
