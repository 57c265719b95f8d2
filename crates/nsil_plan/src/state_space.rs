//! The reachable state space of a planning task as an explicit graph: one node per state
//! reachable from the initial state, one edge per applicable ground action. This is the
//! graph a domain induces, which the domain learner compares, node for node, with the graph
//! it learned from; tests also use it to make ground-truth graphs.

use std::collections::HashSet;

use crate::ground::{atom_name, fluent_predicates, ground, GroundError};
use crate::limit::Limit;
use crate::pddl::{Domain, GroundAtom, Problem};
use crate::planner::step;
use crate::search::{Engine, HeuristicKind};
use crate::state::{self, Registry};
use crate::task::Task;

/// One transition of a [`StateSpace`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Transition {
    /// Source state (index into [`StateSpace::states`]).
    pub from: usize,
    /// Target state.
    pub to: usize,
    /// The action schema's name.
    pub action: String,
    /// The objects bound to its parameters, in order.
    pub args: Vec<String>,
}

/// Every state reachable from a problem's initial state and the transitions between them.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct StateSpace {
    /// Each state's true fluent atoms, e.g. `(on d1 d2)`, sorted; state 0 is the initial
    /// state, the others follow in breadth-first order.
    pub states: Vec<Vec<String>>,
    /// Transitions in breadth-first order of their source, then in ground-action order.
    /// Actions that change nothing appear as self-loops.
    pub transitions: Vec<Transition>,
    /// The states satisfying the problem's goal.
    pub goal_states: Vec<usize>,
    /// The static atoms (true in every state, changed by no action).
    pub statics: Vec<String>,
}

/// Why no state space was returned.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum StateSpaceError {
    /// More states are reachable than allowed.
    #[error("more than {limit} states are reachable")]
    TooManyStates {
        /// The limit that was passed.
        limit: usize,
    },
    /// The limit expired (deadline passed or cancelled).
    #[error("the state space was not enumerated before the deadline")]
    Timeout,
    /// Grounding failed (it cannot with an empty goal; kept so that no path panics).
    #[error("grounding failed: {0}")]
    Grounding(String),
}

/// Enumerates the states reachable in `problem` breadth first, up to `max_states` states.
/// The goal only marks [`StateSpace::goal_states`]; it does not restrict the exploration.
/// `limit` bounds the whole call, grounding included.
pub fn state_space(
    domain: &Domain,
    problem: &Problem,
    max_states: usize,
    limit: &Limit,
) -> Result<StateSpace, StateSpaceError> {
    let mut open = problem.clone();
    open.goal_pos.clear();
    open.goal_neg.clear();
    open.goal_satisfiable = true;
    let task = ground(domain, &open, limit).map_err(|e| match e {
        GroundError::Timeout => StateSpaceError::Timeout,
        GroundError::Unsolvable(r) => StateSpaceError::Grounding(r),
    })?;
    let fluent = fluent_predicates(domain);
    let statics: Vec<String> = problem
        .init
        .iter()
        .filter(|g| !fluent[g.pred])
        .map(|g| atom_name(domain, problem, g))
        .collect();
    let goal = GoalTest::new(domain, problem, &task, &fluent);

    let mut engine =
        Engine::new(&task, HeuristicKind::Add, limit).map_err(|_| StateSpaceError::Timeout)?;
    let mut ticker = limit.ticker();
    let mut reg = Registry::new(task.words());
    reg.insert(&engine.initial());
    // (from, to, operator) while enumerating; names are made once it is complete, so that
    // stopping early frees three numbers per transition, not a string per name.
    let mut found: Vec<(u32, u32, u32)> = Vec::new();
    let mut ops = Vec::new();
    let mut succ = Vec::new();
    let mut cur = Vec::new();
    let mut next = 0usize;
    while next < reg.len() {
        if limit.expired() {
            return Err(StateSpaceError::Timeout);
        }
        cur.clear();
        cur.extend_from_slice(reg.get(next as u32));
        engine.applicable(&cur, &mut ops);
        for &o in &ops {
            if ticker.tick() {
                return Err(StateSpaceError::Timeout);
            }
            engine.apply(&cur, o, &mut succ);
            let (id, new) = reg.insert(&succ);
            if new && reg.len() > max_states {
                return Err(StateSpaceError::TooManyStates { limit: max_states });
            }
            found.push((next as u32, id, o));
        }
        next += 1;
    }
    let mut transitions = Vec::with_capacity(found.len());
    for (from, to, o) in found {
        if ticker.tick() {
            return Err(StateSpaceError::Timeout);
        }
        let s = step(domain, problem, &task, o);
        transitions.push(Transition {
            from: from as usize,
            to: to as usize,
            action: s.action,
            args: s.args,
        });
    }
    let mut states = Vec::with_capacity(reg.len());
    let mut goal_states = Vec::new();
    for id in 0..reg.len() {
        if ticker.tick() {
            return Err(StateSpaceError::Timeout);
        }
        let s = reg.get(id as u32);
        if goal.holds(s) {
            goal_states.push(id);
        }
        let mut atoms: Vec<String> = (0..task.facts.len())
            .filter(|&f| !task.complement[f] && state::has(s, f as u32))
            .map(|f| task.facts[f].clone())
            .collect();
        atoms.sort();
        states.push(atoms);
    }
    Ok(StateSpace {
        states,
        transitions,
        goal_states,
        statics,
    })
}

/// The problem's goal, tested on packed states of a task grounded without it.
struct GoalTest {
    /// False when a static or unreachable part of the goal already fails it.
    possible: bool,
    pos: Vec<u32>,
    neg: Vec<u32>,
}

impl GoalTest {
    fn new(domain: &Domain, problem: &Problem, task: &Task, fluent: &[bool]) -> Self {
        let init: HashSet<&GroundAtom> = problem.init.iter().collect();
        let fact = |g: &GroundAtom| {
            let name = atom_name(domain, problem, g);
            (0..task.facts.len())
                .find(|&f| !task.complement[f] && task.facts[f] == name)
                .map(|f| f as u32)
        };
        let mut t = GoalTest {
            possible: problem.goal_satisfiable,
            pos: Vec::new(),
            neg: Vec::new(),
        };
        for g in &problem.goal_pos {
            if !fluent[g.pred] {
                t.possible &= init.contains(g);
            } else {
                match fact(g) {
                    Some(f) => t.pos.push(f),
                    None => t.possible = false, // never reached
                }
            }
        }
        for g in &problem.goal_neg {
            if !fluent[g.pred] {
                t.possible &= !init.contains(g);
            } else if let Some(f) = fact(g) {
                t.neg.push(f);
            }
        }
        t
    }

    fn holds(&self, s: &[u64]) -> bool {
        self.possible
            && self.pos.iter().all(|&f| state::has(s, f))
            && !self.neg.iter().any(|&f| state::has(s, f))
    }
}
