//! h_FF: the length of a relaxed plan extracted from a relaxed planning graph, as in FF
//! (Hoffmann & Nebel 2001), with helpful actions.
//!
//! The planning graph is rebuilt for every state: each operator keeps a counter of unreached
//! preconditions (reset by one copy per state), facts are stamped with the evaluation that
//! reached them, and construction stops at the first layer where all goals are reached. Extraction goes from the top layer down, choosing for each goal the
//! achiever of the previous layer whose preconditions are easiest (smallest sum of levels),
//! and marks its add effects true at its layer and the next so later goals reuse them.
//! Helpful actions are the applicable operators adding a goal of layer 1.
//!
//! Cost per evaluation: O(reached facts' operators + relaxed plan), no allocation.

use super::{state_facts, Index, Value};
use crate::task::{FactId, Task};

const INF: u32 = u32::MAX;

/// Per-operator extraction marks, stamped with the evaluation they belong to.
#[derive(Clone, Copy, Default)]
struct OpState {
    chosen: u32,
    helpful: u32,
}

/// Per-fact scratch, stamped likewise.
#[derive(Clone, Copy, Default)]
struct FactState {
    stamp: u32,
    level: u32,
    goal: u32,
    true_stamp: u32,
    true_layer: u32,
}

/// Evaluator of h_FF on one task; reuse it for every state.
pub struct FfHeuristic {
    gen: u32,
    counter: Vec<u32>,
    op_level: Vec<u32>,
    ops: Vec<OpState>,
    facts: Vec<FactState>,
    // Scratch.
    layer_facts: Vec<FactId>,
    next_facts: Vec<FactId>,
    layer_ops: Vec<u32>,
    goals_at: Vec<Vec<FactId>>,
    /// Operators of the relaxed plan being extracted.
    chosen: Vec<u32>,
    facts_buf: Vec<FactId>,
}

impl FfHeuristic {
    /// An evaluator for `task`.
    pub fn new(task: &Task) -> Self {
        FfHeuristic {
            gen: 0,
            counter: vec![0; task.ops.len()],
            op_level: vec![INF; task.ops.len()],
            ops: vec![OpState::default(); task.ops.len()],
            facts: vec![FactState::default(); task.facts.len()],
            layer_facts: Vec::new(),
            next_facts: Vec::new(),
            layer_ops: Vec::new(),
            goals_at: Vec::new(),
            chosen: Vec::new(),
            facts_buf: Vec::new(),
        }
    }

    #[inline]
    fn level(&self, f: FactId) -> u32 {
        let fs = &self.facts[f as usize];
        if fs.stamp == self.gen {
            fs.level
        } else {
            INF
        }
    }

    /// h_FF of `state`, or `None` for a dead end (the goal is relaxed-unreachable). When
    /// `helpful` is given it receives the helpful actions (cleared first).
    ///
    /// `reached_by` is the operator that produced `state` when FF's added-goal deletion is
    /// wanted: if the relaxed plan deletes a goal that operator just achieved, that goal
    /// will have to be undone and achieved again, and the state counts as a dead end.
    pub fn eval(
        &mut self,
        task: &Task,
        index: &Index,
        state: &[u64],
        mut helpful: Option<&mut Vec<u32>>,
        reached_by: Option<u32>,
    ) -> Value {
        if let Some(h) = helpful.as_deref_mut() {
            h.clear();
        }
        self.gen = self.gen.wrapping_add(1);
        if self.gen == 0 {
            // Stamps wrapped: reset them once every 2^32 evaluations.
            self.ops.fill(OpState::default());
            self.facts.fill(FactState::default());
            self.gen = 1;
        }
        let gen = self.gen;
        let mut facts = std::mem::take(&mut self.facts_buf);
        state_facts(state, &mut facts);
        self.layer_facts.clear();
        let mut open_goals = task.goal.len();
        for &f in &facts {
            let fs = &mut self.facts[f as usize];
            fs.stamp = gen;
            fs.level = 0;
            self.layer_facts.push(f);
            if index.is_goal[f as usize] {
                open_goals -= 1;
            }
        }
        self.facts_buf = facts;
        if open_goals == 0 {
            return Some(0);
        }
        // Build layers. Counters and levels are reset wholesale (a memcpy and a memset of a
        // few KB), which costs less than a branch on a stamp at every decrement.
        let mut level = 0u32;
        self.counter.copy_from_slice(&index.pre_count);
        self.op_level.fill(INF);
        self.layer_ops.clear();
        for &o in &index.no_pre {
            self.op_level[o as usize] = 0;
            self.layer_ops.push(o);
        }
        loop {
            for &f in &self.layer_facts {
                for &o in index.pre_of.row(f as usize) {
                    let c = &mut self.counter[o as usize];
                    *c -= 1;
                    if *c == 0 {
                        self.op_level[o as usize] = level;
                        self.layer_ops.push(o);
                    }
                }
            }
            self.next_facts.clear();
            for &o in &self.layer_ops {
                for &a in index.add.row(o as usize) {
                    let fs = &mut self.facts[a as usize];
                    if fs.stamp != gen {
                        fs.stamp = gen;
                        fs.level = level + 1;
                        self.next_facts.push(a);
                        if index.is_goal[a as usize] {
                            open_goals -= 1;
                        }
                    }
                }
            }
            self.layer_ops.clear();
            level += 1;
            if open_goals == 0 {
                break;
            }
            if self.next_facts.is_empty() {
                return None;
            }
            std::mem::swap(&mut self.layer_facts, &mut self.next_facts);
        }
        // Extract a relaxed plan.
        let top = level as usize;
        if self.goals_at.len() <= top {
            self.goals_at.resize_with(top + 1, Vec::new);
        }
        for g in &mut self.goals_at[..=top] {
            g.clear();
        }
        for &g in &task.goal {
            let l = self.level(g);
            let fs = &mut self.facts[g as usize];
            if l > 0 && fs.goal != gen {
                fs.goal = gen;
                self.goals_at[l as usize].push(g);
            }
        }
        let mut h = 0u32;
        self.chosen.clear();
        for i in (1..=top).rev() {
            let layer = i as u32;
            let mut k = 0;
            while k < self.goals_at[i].len() {
                let g = self.goals_at[i][k];
                k += 1;
                // Already made true at layer i by an operator chosen above?
                let fs = self.facts[g as usize];
                if fs.true_stamp == gen && (fs.true_layer == layer || fs.true_layer + 1 == layer) {
                    continue;
                }
                // The achiever at layer i - 1 with the easiest preconditions.
                let mut best = u32::MAX;
                let mut best_cost = u32::MAX;
                for &o in index.achievers.row(g as usize) {
                    if self.op_level[o as usize] == layer - 1 {
                        let cost: u32 = index
                            .pre
                            .row(o as usize)
                            .iter()
                            .map(|&p| self.level(p))
                            .sum();
                        if cost < best_cost {
                            best_cost = cost;
                            best = o;
                        }
                    }
                }
                debug_assert!(
                    best != u32::MAX,
                    "a goal at layer {i} has an achiever at {}",
                    i - 1
                );
                let bu = best as usize;
                if self.ops[bu].chosen != gen {
                    self.ops[bu].chosen = gen;
                    self.chosen.push(best);
                    h += 1;
                }
                for &p in index.pre.row(bu) {
                    let l = self.level(p);
                    let ps = &mut self.facts[p as usize];
                    // True at time i - 1 already (marks cover a layer and the next)?
                    let marked_before = ps.true_stamp == gen
                        && (ps.true_layer == layer - 1 || ps.true_layer + 2 == layer);
                    if l > 0 && ps.goal != gen && !marked_before {
                        ps.goal = gen;
                        self.goals_at[l as usize].push(p);
                    }
                }
                for &a in index.add.row(bu) {
                    // Marked true at layers i - 1 and i: store i - 1 (the checks accept t, t+1).
                    let fs = &mut self.facts[a as usize];
                    fs.true_stamp = gen;
                    fs.true_layer = layer - 1;
                }
            }
        }
        if let Some(last) = reached_by {
            let achieved = index.goal_add.row(last as usize);
            let undoes = |o: &u32| {
                index
                    .del
                    .row(*o as usize)
                    .iter()
                    .any(|d| achieved.contains(d))
            };
            if !achieved.is_empty() && self.chosen.iter().any(undoes) {
                return None;
            }
        }
        if let Some(out) = helpful {
            for &g in &self.goals_at[1] {
                for &o in index.achievers.row(g as usize) {
                    let os = &mut self.ops[o as usize];
                    if self.op_level[o as usize] == 0 && os.helpful != gen {
                        os.helpful = gen;
                        out.push(o);
                    }
                }
            }
        }
        Some(h)
    }
}
