//! h_add: the sum over goals of relaxed fact costs, where a fact costs 0 in the state and
//! otherwise 1 plus the cost of its cheapest achiever's preconditions (summed). Computed by a
//! Dijkstra-like sweep: an operator's cost is known once its last precondition is settled.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use super::{seed_sweep, settle, Index, Value};
use crate::task::{FactId, Task};

/// Evaluator of h_add on one task; reuse it for every state.
pub struct AddHeuristic {
    cost: Vec<u64>,
    done: Vec<bool>,
    op_counter: Vec<u32>,
    op_cost: Vec<u64>,
    heap: BinaryHeap<Reverse<(u64, FactId)>>,
    facts: Vec<FactId>,
}

impl AddHeuristic {
    /// An evaluator for `task`.
    pub fn new(task: &Task) -> Self {
        let nf = task.facts.len();
        AddHeuristic {
            cost: vec![u64::MAX; nf],
            done: vec![false; nf],
            op_counter: vec![0; task.ops.len()],
            op_cost: vec![0; task.ops.len()],
            heap: BinaryHeap::new(),
            facts: Vec::new(),
        }
    }

    /// h_add of `state`, or `None` for a dead end.
    pub fn eval(&mut self, task: &Task, index: &Index, state: &[u64]) -> Value {
        self.cost.fill(u64::MAX);
        self.done.fill(false);
        self.op_counter.copy_from_slice(&index.pre_count);
        self.op_cost.fill(1);
        seed_sweep(state, &mut self.facts, &mut self.cost, &mut self.heap);
        for &o in &index.no_pre {
            for &a in index.add.row(o as usize) {
                if self.cost[a as usize] > 1 {
                    self.cost[a as usize] = 1;
                    self.heap.push(Reverse((1, a)));
                }
            }
        }
        while let Some((c, f)) = settle(&mut self.heap, &mut self.done, &self.cost) {
            for &o in index.pre_of.row(f as usize) {
                let ou = o as usize;
                self.op_cost[ou] = self.op_cost[ou].saturating_add(c);
                self.op_counter[ou] -= 1;
                if self.op_counter[ou] == 0 {
                    let oc = self.op_cost[ou];
                    for &a in index.add.row(ou) {
                        if oc < self.cost[a as usize] {
                            self.cost[a as usize] = oc;
                            self.heap.push(Reverse((oc, a)));
                        }
                    }
                }
            }
        }
        let mut h: u64 = 0;
        for &g in &task.goal {
            let c = self.cost[g as usize];
            if c == u64::MAX {
                return None;
            }
            h = h.saturating_add(c);
        }
        Some(h.min(u32::MAX as u64 - 1) as u32)
    }
}
