//! Heuristics over the grounded task: [`ff`] (FF's relaxed-plan heuristic with helpful
//! actions) and [`add`] (h_add, the sum of relaxed fact costs).

pub mod add;
pub mod ff;

use crate::task::{FactId, Task};

/// Compressed rows: row `i` is `items[off[i]..off[i + 1]]`. One allocation for all rows keeps
/// the heuristics' inner loops on contiguous memory.
pub struct Rows {
    off: Vec<u32>,
    items: Vec<u32>,
}

impl Rows {
    fn from_lists(lists: &[Vec<u32>]) -> Self {
        let mut off = Vec::with_capacity(lists.len() + 1);
        off.push(0);
        let mut items = Vec::new();
        for l in lists {
            items.extend_from_slice(l);
            off.push(items.len() as u32);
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
    /// Builds the index of `task`.
    pub fn new(task: &Task) -> Self {
        let nf = task.facts.len();
        let mut pre_of = vec![Vec::new(); nf];
        let mut achievers = vec![Vec::new(); nf];
        let mut no_pre = Vec::new();
        for (i, op) in task.ops.iter().enumerate() {
            for &p in &op.pre {
                pre_of[p as usize].push(i as u32);
            }
            for &a in &op.add {
                achievers[a as usize].push(i as u32);
            }
            if op.pre.is_empty() {
                no_pre.push(i as u32);
            }
        }
        let mut is_goal = vec![false; nf];
        for &g in &task.goal {
            is_goal[g as usize] = true;
        }
        let pres: Vec<Vec<u32>> = task.ops.iter().map(|o| o.pre.clone()).collect();
        let adds: Vec<Vec<u32>> = task.ops.iter().map(|o| o.add.clone()).collect();
        let dels: Vec<Vec<u32>> = task.ops.iter().map(|o| o.del.clone()).collect();
        let goal_adds: Vec<Vec<u32>> = adds
            .iter()
            .map(|a| a.iter().copied().filter(|&f| is_goal[f as usize]).collect())
            .collect();
        Index {
            pre_of: Rows::from_lists(&pre_of),
            achievers: Rows::from_lists(&achievers),
            pre: Rows::from_lists(&pres),
            add: Rows::from_lists(&adds),
            del: Rows::from_lists(&dels),
            goal_add: Rows::from_lists(&goal_adds),
            pre_count: task.ops.iter().map(|o| o.pre.len() as u32).collect(),
            no_pre,
            is_goal,
        }
    }
}

/// The value of a heuristic: a finite estimate or a dead end.
pub type Value = Option<u32>;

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
