//! Heuristics over the grounded task: [`ff`] (FF's relaxed-plan heuristic with helpful
//! actions) and [`add`] (h_add, the sum of relaxed fact costs) guide the satisficing
//! searches; [`max`] (h_max) and [`lmcut`] (LM-cut) are admissible, for optimal search.

pub mod add;
pub mod ff;
pub mod lmcut;
pub mod max;

use crate::limit::Limit;
use crate::task::{FactId, Task};

/// Compressed rows: row `i` is `items[off[i]..off[i + 1]]`. One allocation for all rows keeps
/// the heuristics' inner loops on contiguous memory.
pub struct Rows {
    off: Vec<u32>,
    items: Vec<u32>,
}

impl Rows {
    /// One row per item of `rows`, in order.
    fn from_rows<'a>(rows: impl ExactSizeIterator<Item = &'a [u32]>) -> Self {
        let mut off = Vec::with_capacity(rows.len() + 1);
        off.push(0);
        let mut items = Vec::new();
        for r in rows {
            items.extend_from_slice(r);
            off.push(items.len() as u32);
        }
        Rows { off, items }
    }

    /// `n` rows: row `i` lists, in order, the `j` whose list `lists(j)` holds `i` (the
    /// transpose of `count` lists, built by counting, without a list per row).
    fn transpose<'a>(n: usize, count: usize, lists: impl Fn(usize) -> &'a [u32]) -> Self {
        let mut off = vec![0u32; n + 1];
        for j in 0..count {
            for &i in lists(j) {
                off[i as usize + 1] += 1;
            }
        }
        for i in 0..n {
            off[i + 1] += off[i];
        }
        let mut fill = off.clone();
        let mut items = vec![0u32; off[n] as usize];
        for j in 0..count {
            for &i in lists(j) {
                items[fill[i as usize] as usize] = j as u32;
                fill[i as usize] += 1;
            }
        }
        Rows { off, items }
    }

    /// Row `i`.
    #[inline]
    pub fn row(&self, i: usize) -> &[u32] {
        &self.items[self.off[i] as usize..self.off[i + 1] as usize]
    }
}

/// Static index of a task shared by the heuristics and the successor generator.
pub struct Index {
    /// For each fact, the operators having it as a precondition.
    pub pre_of: Rows,
    /// For each fact, the operators adding it.
    pub achievers: Rows,
    /// Each operator's preconditions.
    pub pre: Rows,
    /// Each operator's add effects.
    pub add: Rows,
    /// Each operator's delete effects.
    pub del: Rows,
    /// Each operator's add effects that are goals.
    pub goal_add: Rows,
    /// Number of preconditions of each operator.
    pub pre_count: Vec<u32>,
    /// Operators without preconditions.
    pub no_pre: Vec<u32>,
    /// Whether each fact is a goal.
    pub is_goal: Vec<bool>,
}

impl Index {
    /// Builds the index of `task`: a few flat arrays, no allocation per fact or operator
    /// (tasks with millions of operators are indexed in a fraction of a second).
    pub fn new(task: &Task) -> Self {
        Self::within(task, &Limit::none()).expect("no limit")
    }

    /// [`Index::new`], giving up (`None`) once `limit` expires; asked between arrays.
    pub fn within(task: &Task, limit: &Limit) -> Option<Self> {
        let nf = task.facts.len();
        let ops = &task.ops;
        let no_pre = (0..ops.len() as u32)
            .filter(|&i| ops[i as usize].pre.is_empty())
            .collect();
        let mut is_goal = vec![false; nf];
        for &g in &task.goal {
            is_goal[g as usize] = true;
        }
        let mut goal_add = Vec::new();
        let mut goal_off = Vec::with_capacity(ops.len() + 1);
        goal_off.push(0);
        for o in ops {
            goal_add.extend(o.add.iter().copied().filter(|&f| is_goal[f as usize]));
            goal_off.push(goal_add.len() as u32);
        }
        let check = |rows: Rows| (!limit.expired()).then_some(rows);
        Some(Index {
            pre_of: check(Rows::transpose(nf, ops.len(), |j| &ops[j].pre))?,
            achievers: check(Rows::transpose(nf, ops.len(), |j| &ops[j].add))?,
            pre: check(Rows::from_rows(ops.iter().map(|o| o.pre.as_slice())))?,
            add: check(Rows::from_rows(ops.iter().map(|o| o.add.as_slice())))?,
            del: check(Rows::from_rows(ops.iter().map(|o| o.del.as_slice())))?,
            goal_add: Rows {
                off: goal_off,
                items: goal_add,
            },
            pre_count: task.ops.iter().map(|o| o.pre.len() as u32).collect(),
            no_pre,
            is_goal,
        })
    }
}

/// The value of a heuristic: a finite estimate or a dead end.
pub type Value = Option<u32>;

/// Starts a relaxed exploration from a packed state: its facts (into `facts`) at cost 0,
/// each queued on `heap` (h_add and h_max then run Dijkstra-like sweeps from them).
pub(crate) fn seed_sweep(
    state: &[u64],
    facts: &mut Vec<FactId>,
    cost: &mut [u64],
    heap: &mut std::collections::BinaryHeap<std::cmp::Reverse<(u64, FactId)>>,
) {
    heap.clear();
    state_facts(state, facts);
    for &f in facts.iter() {
        cost[f as usize] = 0;
        heap.push(std::cmp::Reverse((0, f)));
    }
}

/// The next fact a sweep settles: the cheapest queued one not settled yet (entries left
/// stale by a cheaper one skipped), marked done.
pub(crate) fn settle(
    heap: &mut std::collections::BinaryHeap<std::cmp::Reverse<(u64, FactId)>>,
    done: &mut [bool],
    cost: &[u64],
) -> Option<(u64, FactId)> {
    while let Some(std::cmp::Reverse((c, f))) = heap.pop() {
        if done[f as usize] || c > cost[f as usize] {
            continue;
        }
        done[f as usize] = true;
        return Some((c, f));
    }
    None
}

/// Facts set in a packed state.
pub(crate) fn state_facts(state: &[u64], out: &mut Vec<FactId>) {
    out.clear();
    for (w, &bits) in state.iter().enumerate() {
        let mut b = bits;
        while b != 0 {
            let t = b.trailing_zeros();
            out.push((w as u32) * 64 + t);
            b &= b - 1;
        }
    }
}
