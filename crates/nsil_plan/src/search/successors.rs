//! Successor generation: which operators apply in a packed state, and their successors.
//! One index for every search (the heuristic searches through [`super::Engine`], blind
//! breadth-first search directly, as it needs no heuristic).

use rustc_hash::FxHashMap;

use crate::heuristic::state_facts;
use crate::state;
use crate::task::{FactId, Task};

/// Operators sharing the fact they are filed under and the next fact checked.
struct Group {
    /// The second fact every operator of the group needs (`None`: they need only one).
    fact: Option<FactId>,
    ops: Vec<u32>,
}

/// Operators filed under one of their preconditions, so that a state's applicable
/// operators are found from its true facts alone; those without any are always candidates.
///
/// Each operator is filed under the precondition the fewest operators have (on Hanoi,
/// `(on ?disc ?from)`, not `(clear ?to)`, which a dozen times more share), and the
/// operators filed under one fact are grouped by the precondition most of them share: one
/// failed check skips the whole group (a disc that is not clear rules out every move of it).
pub struct Successors {
    filed: Vec<Vec<Group>>,
    always: Vec<u32>,
    facts: Vec<FactId>,
}

impl Successors {
    /// The index of `task`'s operators.
    pub fn new(task: &Task) -> Self {
        let mut uses = vec![0u32; task.facts.len()];
        for op in &task.ops {
            for &p in &op.pre {
                uses[p as usize] += 1;
            }
        }
        // The rarest; ties by fact id, so the index depends on the task alone.
        let rarest = |pre: &[FactId]| pre.iter().copied().min_by_key(|&p| (uses[p as usize], p));
        let mut buckets: Vec<Vec<u32>> = vec![Vec::new(); task.facts.len()];
        let mut always = Vec::new();
        for (i, op) in task.ops.iter().enumerate() {
            match rarest(&op.pre) {
                Some(first) => buckets[first as usize].push(i as u32),
                None => always.push(i as u32),
            }
        }
        let filed = buckets
            .into_iter()
            .enumerate()
            .map(|(f, ops)| groups(task, f as FactId, ops))
            .collect();
        Successors {
            filed,
            always,
            facts: Vec::new(),
        }
    }

    /// The operators of `task` applicable in `s`, in operator order.
    pub fn applicable(&mut self, task: &Task, s: &[u64], out: &mut Vec<u32>) {
        out.clear();
        out.extend_from_slice(&self.always);
        let mut facts = std::mem::take(&mut self.facts);
        state_facts(s, &mut facts);
        for &f in &facts {
            for g in &self.filed[f as usize] {
                if g.fact.is_some_and(|p| !state::has(s, p)) {
                    continue;
                }
                for &o in &g.ops {
                    if task.ops[o as usize].pre.iter().all(|&p| state::has(s, p)) {
                        out.push(o);
                    }
                }
            }
        }
        self.facts = facts;
        out.sort_unstable();
    }
}

/// Groups made under one fact at most; the operators left form one last group. Each group
/// costs a pass over the rest, so a fact with thousands of operators and as many distinct
/// preconditions would otherwise take quadratic time to index.
const MAX_GROUPS: usize = 16;

/// The operators `ops` filed under `fact`, grouped: repeatedly, those sharing the
/// precondition most of the rest share (ties by fact id), until none is shared (or
/// [`MAX_GROUPS`] are made).
fn groups(task: &Task, fact: FactId, mut ops: Vec<u32>) -> Vec<Group> {
    let mut out = Vec::new();
    let mut count: FxHashMap<FactId, u32> = FxHashMap::default();
    while !ops.is_empty() {
        count.clear();
        for &o in &ops {
            for &p in &task.ops[o as usize].pre {
                if p != fact {
                    *count.entry(p).or_insert(0) += 1;
                }
            }
        }
        let best = count
            .iter()
            .map(|(&p, &n)| (p, n))
            .max_by_key(|&(p, n)| (n, std::cmp::Reverse(p)));
        match best {
            Some((p, n)) if out.len() + 1 < MAX_GROUPS && (n > 1 || ops.len() == 1) => {
                let (with, rest): (Vec<u32>, Vec<u32>) = ops
                    .iter()
                    .partition(|&&o| task.ops[o as usize].pre.contains(&p));
                out.push(Group {
                    fact: Some(p),
                    ops: with,
                });
                ops = rest;
            }
            _ => {
                out.push(Group {
                    fact: None,
                    ops: std::mem::take(&mut ops),
                });
            }
        }
    }
    out
}

/// The successor of `s` by operator `o` of `task`, written into `out`.
pub fn apply(task: &Task, s: &[u64], o: u32, out: &mut Vec<u64>) {
    out.clear();
    out.extend_from_slice(s);
    let op = &task.ops[o as usize];
    for &d in &op.del {
        state::clear(out, d);
    }
    for &a in &op.add {
        state::set(out, a);
    }
}
