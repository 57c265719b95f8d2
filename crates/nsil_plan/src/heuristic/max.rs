//! h_max: the cost of the most expensive goal, where a fact costs 0 in the state and otherwise
//! its cheapest achiever's cost plus that achiever's most expensive precondition. Admissible,
//! so A* with it finds optimal plans; it is also the first round of [`super::lmcut`], which is
//! why the sweep takes operator costs and records each operator's most expensive
//! precondition (its *precondition choice*).

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use super::{seed_sweep, settle, Index, Value};
use crate::task::{FactId, Task};

/// An operator's precondition choice when it has no preconditions (or was never reached).
pub(crate) const NO_FACT: FactId = FactId::MAX;

/// A fact that is unreachable ignoring deletes.
pub(crate) const UNREACHED: u64 = u64::MAX;

/// The h_max sweep over one task, with scratch space reused for every state.
pub struct MaxSweep {
    /// Each fact's cost after [`MaxSweep::run`] ([`UNREACHED`] if unreachable).
    pub(crate) cost: Vec<u64>,
    /// Whether each operator became applicable in the relaxation.
    pub(crate) reached: Vec<bool>,
    /// Each reached operator's most expensive precondition ([`NO_FACT`] if it has none).
    pub(crate) choice: Vec<FactId>,
    counter: Vec<u32>,
    done: Vec<bool>,
    heap: BinaryHeap<Reverse<(u64, FactId)>>,
    /// The state's facts, as the last [`MaxSweep::run`] found them.
    pub(crate) facts: Vec<FactId>,
}

impl MaxSweep {
    /// A sweep for `task`.
    pub fn new(task: &Task) -> Self {
        let (nf, no) = (task.facts.len(), task.ops.len());
        MaxSweep {
            cost: vec![UNREACHED; nf],
            reached: vec![false; no],
            choice: vec![NO_FACT; no],
            counter: vec![0; no],
            done: vec![false; nf],
            heap: BinaryHeap::new(),
            facts: Vec::new(),
        }
    }

    /// Computes every fact's h_max cost from `state` under operator costs `op_cost`.
    ///
    /// Dijkstra's order settles facts by nondecreasing cost, so the precondition that
    /// completes an operator is one of its most expensive: that is its recorded choice.
    pub(crate) fn run(&mut self, index: &Index, state: &[u64], op_cost: &[u32]) {
        self.cost.fill(UNREACHED);
        self.done.fill(false);
        self.reached.fill(false);
        self.choice.fill(NO_FACT);
        self.counter.copy_from_slice(&index.pre_count);
        seed_sweep(state, &mut self.facts, &mut self.cost, &mut self.heap);
        for &o in &index.no_pre {
            self.reached[o as usize] = true;
            self.relax(index, o as usize, 0, op_cost);
        }
        while let Some((c, f)) = settle(&mut self.heap, &mut self.done, &self.cost) {
            for &o in index.pre_of.row(f as usize) {
                let ou = o as usize;
                self.counter[ou] -= 1;
                if self.counter[ou] == 0 {
                    self.reached[ou] = true;
                    self.choice[ou] = f;
                    self.relax(index, ou, c, op_cost);
                }
            }
        }
    }

    /// Offers operator `o`'s add effects the cost `pre + op_cost[o]`.
    fn relax(&mut self, index: &Index, o: usize, pre: u64, op_cost: &[u32]) {
        let c = pre + u64::from(op_cost[o]);
        for &a in index.add.row(o) {
            if c < self.cost[a as usize] {
                self.cost[a as usize] = c;
                self.heap.push(Reverse((c, a)));
            }
        }
    }

    /// The most expensive goal and its cost after [`MaxSweep::run`]; `None` if a goal is
    /// unreachable. With no goals, `(NO_FACT, 0)`.
    pub(crate) fn goal(&self, task: &Task) -> Option<(FactId, u64)> {
        let mut worst = (NO_FACT, 0);
        for &g in &task.goal {
            let c = self.cost[g as usize];
            if c == UNREACHED {
                return None;
            }
            if worst.0 == NO_FACT || c > worst.1 {
                worst = (g, c);
            }
        }
        Some(worst)
    }
}

/// Evaluator of h_max with unit operator costs; reuse it for every state.
pub struct MaxHeuristic {
    sweep: MaxSweep,
    unit: Vec<u32>,
}

impl MaxHeuristic {
    /// An evaluator for `task`.
    pub fn new(task: &Task) -> Self {
        MaxHeuristic {
            sweep: MaxSweep::new(task),
            unit: vec![1; task.ops.len()],
        }
    }

    /// h_max of `state`, or `None` for a dead end.
    pub fn eval(&mut self, task: &Task, index: &Index, state: &[u64]) -> Value {
        self.sweep.run(index, state, &self.unit);
        let (_, c) = self.sweep.goal(task)?;
        Some(c.min(u64::from(u32::MAX - 1)) as u32)
    }
}
