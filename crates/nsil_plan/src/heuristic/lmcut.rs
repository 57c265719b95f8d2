//! LM-cut (Helmert and Domshlak, 2009): an admissible heuristic that sums the costs of
//! disjunctive action landmarks found one cut at a time. Each round runs h_max under the
//! current operator costs, follows every operator's most expensive precondition to its add
//! effects (the justification graph), and cuts that graph between the state and the goal:
//! the operators crossing the cut form a landmark (every plan uses one of them). The cheapest
//! one's cost is added to the estimate and taken off every operator of the cut, and the next
//! round starts, until the goal costs nothing. Never above the optimal plan length and at
//! least h_max, usually much closer to the optimum: what makes optimal search affordable.

use super::max::{MaxSweep, NO_FACT};
use super::{Index, Value};
use crate::task::{FactId, Task};

/// Evaluator of LM-cut with unit operator costs; reuse it for every state.
pub struct LmCutHeuristic {
    sweep: MaxSweep,
    cost: Vec<u32>,
    /// Facts from which the goal is reached over operators that cost nothing any more.
    goal_zone: Vec<bool>,
    /// Facts reached from the state without entering the goal zone.
    before: Vec<bool>,
    in_cut: Vec<bool>,
    cut: Vec<u32>,
    stack: Vec<FactId>,
}

impl LmCutHeuristic {
    /// An evaluator for `task`.
    pub fn new(task: &Task) -> Self {
        let (nf, no) = (task.facts.len(), task.ops.len());
        LmCutHeuristic {
            sweep: MaxSweep::new(task),
            cost: vec![1; no],
            goal_zone: vec![false; nf],
            before: vec![false; nf],
            in_cut: vec![false; no],
            cut: Vec::new(),
            stack: Vec::new(),
        }
    }

    /// LM-cut of `state`, or `None` for a dead end (a goal unreachable ignoring deletes).
    pub fn eval(&mut self, task: &Task, index: &Index, state: &[u64]) -> Value {
        self.cost.fill(1);
        let mut h: u64 = 0;
        loop {
            self.sweep.run(index, state, &self.cost);
            let (worst, c) = self.sweep.goal(task)?;
            if c == 0 {
                break;
            }
            self.mark_goal_zone(index, worst);
            self.find_cut(index);
            // Every operator of the cut costs at least 1 (see `find_cut`), so each round
            // zeroes at least one operator and the loop ends within #operators rounds.
            let m = self
                .cut
                .iter()
                .map(|&o| self.cost[o as usize])
                .min()
                .expect("a goal costing more than 0 has a cut");
            h += u64::from(m);
            for &o in &self.cut {
                self.cost[o as usize] -= m;
                self.in_cut[o as usize] = false;
            }
        }
        Some(h.min(u64::from(u32::MAX - 1)) as u32)
    }

    /// The goal zone: `worst` (the goal's most expensive precondition) and every fact from
    /// which it is reached over justification edges of operators that now cost 0.
    fn mark_goal_zone(&mut self, index: &Index, worst: FactId) {
        self.goal_zone.fill(false);
        self.goal_zone[worst as usize] = true;
        self.stack.clear();
        self.stack.push(worst);
        while let Some(f) = self.stack.pop() {
            for &o in index.achievers.row(f as usize) {
                let ou = o as usize;
                if !self.sweep.reached[ou] || self.cost[ou] != 0 {
                    continue;
                }
                // A free operator without preconditions would make the goal free.
                let p = self.sweep.choice[ou];
                if p != NO_FACT && !self.goal_zone[p as usize] {
                    self.goal_zone[p as usize] = true;
                    self.stack.push(p);
                }
            }
        }
    }

    /// The operators whose chosen precondition is reached from the state without entering
    /// the goal zone and that add a goal-zone fact. Their cost is positive: a free one would
    /// have put its precondition in the goal zone. No state fact is in the goal zone, since
    /// goal-zone facts cost at least as much as the goal, which costs more than 0.
    fn find_cut(&mut self, index: &Index) {
        self.before.fill(false);
        self.cut.clear();
        self.stack.clear();
        for &f in &self.sweep.facts {
            self.before[f as usize] = true;
            self.stack.push(f);
        }
        for &o in &index.no_pre {
            self.cross(index, o);
        }
        while let Some(f) = self.stack.pop() {
            for &o in index.pre_of.row(f as usize) {
                if self.sweep.reached[o as usize] && self.sweep.choice[o as usize] == f {
                    self.cross(index, o);
                }
            }
        }
    }

    /// Follows operator `o`'s justification edges from the zone before the goal.
    fn cross(&mut self, index: &Index, o: u32) {
        for &a in index.add.row(o as usize) {
            let au = a as usize;
            if self.goal_zone[au] {
                if !self.in_cut[o as usize] {
                    self.in_cut[o as usize] = true;
                    self.cut.push(o);
                }
            } else if !self.before[au] {
                self.before[au] = true;
                self.stack.push(a);
            }
        }
    }
}
