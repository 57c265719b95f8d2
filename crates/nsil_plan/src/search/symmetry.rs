//! Symmetries of a grounded task, for breadth-first search over one state of each orbit.
//!
//! A symmetry here is a swap of two objects that maps every fact to a fact, every operator
//! to an operator (with its preconditions and effects mapped alike) and the goal to itself.
//! On Hanoi the two pegs the tower does not end on are such a pair: of two states that
//! differ by swapping them, one reaches the goal in as many steps as the other, so search
//! needs only one of them, which halves the states. The initial state need not be symmetric.
//!
//! Up to [`MAX_SWAPS`] disjoint swaps are kept; they commute, so the group they make is
//! every subset of them, an element written as a bit mask, its own inverse. A state's
//! canonical form is the least of its images (as words, last word first).

use rustc_hash::FxHashMap;

use crate::limit::Limit;
use crate::state;
use crate::task::{FactId, Task};

/// The most swaps kept (the group has 2^k elements; each generated state is mapped by
/// every one of them).
pub const MAX_SWAPS: usize = 3;

/// The symmetries found and each group element's permutation of facts and operators.
pub struct Symmetries {
    /// Per element (bit mask over the swaps): the image of each fact.
    facts: Vec<Vec<FactId>>,
    /// Per element: the image of each operator.
    ops: Vec<Vec<u32>>,
    /// The swapped objects' names, for messages.
    pub swaps: Vec<(String, String)>,
}

/// The object names of `task` by index, read off its operators (objects in no operator
/// change nothing and are not swapped).
fn object_names(task: &Task) -> Vec<Option<String>> {
    let mut names: Vec<Option<String>> = Vec::new();
    for (op, name) in task.ops.iter().zip(&task.op_names) {
        let words: Vec<&str> = name
            .trim_matches(|c| c == '(' || c == ')')
            .split_whitespace()
            .skip(1)
            .collect();
        if words.len() != op.args.len() {
            continue;
        }
        for (&a, w) in op.args.iter().zip(words) {
            let a = a as usize;
            if names.len() <= a {
                names.resize(a + 1, None);
            }
            names[a].get_or_insert_with(|| w.to_owned());
        }
    }
    names
}

fn renamed(name: &str, a: &str, b: &str) -> String {
    let inner = name.trim_start_matches('(').trim_end_matches(')');
    let words: Vec<&str> = inner
        .split_whitespace()
        .enumerate()
        .map(|(i, w)| match w {
            _ if i == 0 => w,
            w if w == a => b,
            w if w == b => a,
            w => w,
        })
        .collect();
    format!("({})", words.join(" "))
}

impl Symmetries {
    /// The swaps of `task`'s objects that are symmetries, up to [`MAX_SWAPS`] disjoint ones;
    /// `None` if there are none (or the limit expired while looking).
    pub fn find(task: &Task, limit: &Limit) -> Option<Symmetries> {
        let names = object_names(task);
        let fact_id: FxHashMap<&str, FactId> = task
            .facts
            .iter()
            .enumerate()
            .map(|(i, f)| (f.as_str(), i as FactId))
            .collect();
        let op_id: FxHashMap<(usize, &[u32]), u32> = task
            .ops
            .iter()
            .enumerate()
            .map(|(i, o)| ((o.action, o.args.as_slice()), i as u32))
            .collect();
        // Quick filter: a swap can only map objects used as often, in operators and goals.
        let mut uses = vec![(0usize, 0usize); names.len()];
        for op in &task.ops {
            for &a in &op.args {
                uses[a as usize].0 += 1;
            }
        }
        let index: FxHashMap<&str, usize> = names
            .iter()
            .enumerate()
            .filter_map(|(i, n)| n.as_deref().map(|n| (n, i)))
            .collect();
        for &g in &task.goal {
            for w in task.facts[g as usize]
                .trim_matches(|c| c == '(' || c == ')')
                .split_whitespace()
                .skip(1)
            {
                if let Some(&i) = index.get(w) {
                    uses[i].1 += 1;
                }
            }
        }
        let mut chosen: Vec<(usize, usize, Vec<FactId>, Vec<u32>)> = Vec::new();
        let mut taken = vec![false; names.len()];
        'pairs: for a in 0..names.len() {
            for b in a + 1..names.len() {
                if chosen.len() == MAX_SWAPS {
                    break 'pairs;
                }
                if limit.expired() {
                    return None;
                }
                let (Some(na), Some(nb)) = (&names[a], &names[b]) else {
                    continue;
                };
                if taken[a] || taken[b] || uses[a] != uses[b] {
                    continue;
                }
                if let Some((f, o)) = swap(task, &fact_id, &op_id, (a as u32, b as u32), (na, nb)) {
                    taken[a] = true;
                    taken[b] = true;
                    chosen.push((a, b, f, o));
                }
            }
        }
        if chosen.is_empty() {
            return None;
        }
        let k = chosen.len();
        let mut facts = Vec::with_capacity(1 << k);
        let mut ops = Vec::with_capacity(1 << k);
        for mask in 0..1usize << k {
            let mut f: Vec<FactId> = (0..task.facts.len() as FactId).collect();
            let mut o: Vec<u32> = (0..task.ops.len() as u32).collect();
            for (bit, (_, _, sf, so)) in chosen.iter().enumerate() {
                if mask >> bit & 1 == 1 {
                    f.iter_mut().for_each(|x| *x = sf[*x as usize]);
                    o.iter_mut().for_each(|x| *x = so[*x as usize]);
                }
            }
            facts.push(f);
            ops.push(o);
        }
        let swaps = chosen
            .iter()
            .map(|(a, b, _, _)| {
                (
                    names[*a].clone().unwrap_or_default(),
                    names[*b].clone().unwrap_or_default(),
                )
            })
            .collect();
        Some(Symmetries { facts, ops, swaps })
    }

    /// How many group elements there are (the identity included).
    pub fn elements(&self) -> usize {
        self.facts.len()
    }

    /// The image of operator `o` under element `g`.
    pub fn op(&self, g: u8, o: u32) -> u32 {
        self.ops[g as usize][o as usize]
    }

    /// Writes the canonical form of `s` into `out` (the least image of `s`); returns the
    /// element that maps `s` to it. `facts` and `image` are scratch space.
    pub fn canonical(
        &self,
        s: &[u64],
        out: &mut Vec<u64>,
        facts: &mut Vec<FactId>,
        image: &mut Vec<u64>,
    ) -> u8 {
        out.clear();
        out.extend_from_slice(s);
        crate::heuristic::state_facts(s, facts);
        let mut best = 0u8;
        for g in 1..self.facts.len() {
            image.clear();
            image.resize(s.len(), 0);
            for &f in facts.iter() {
                state::set(image, self.facts[g][f as usize]);
            }
            if image.iter().rev().lt(out.iter().rev()) {
                std::mem::swap(out, image);
                best = g as u8;
            }
        }
        best
    }
}

/// The fact and operator maps of swapping objects `a` and `b` (named `na`, `nb`), if the
/// swap is a symmetry of `task`.
fn swap(
    task: &Task,
    fact_id: &FxHashMap<&str, FactId>,
    op_id: &FxHashMap<(usize, &[u32]), u32>,
    (a, b): (u32, u32),
    (na, nb): (&str, &str),
) -> Option<(Vec<FactId>, Vec<u32>)> {
    // The goal first: it tells most pairs apart (every block of a random blocksworld goal)
    // at the cost of renaming a few facts, not all of them.
    let image = |f: FactId| {
        fact_id
            .get(renamed(&task.facts[f as usize], na, nb).as_str())
            .copied()
    };
    let mut goal = task
        .goal
        .iter()
        .map(|&g| image(g))
        .collect::<Option<Vec<FactId>>>()?;
    goal.sort_unstable();
    if goal != task.goal {
        return None;
    }
    let facts = (0..task.facts.len() as FactId)
        .map(image)
        .collect::<Option<Vec<FactId>>>()?;
    let mut ops = Vec::with_capacity(task.ops.len());
    let mut args = Vec::new();
    let mapped = |list: &[FactId]| {
        let mut v: Vec<FactId> = list.iter().map(|&f| facts[f as usize]).collect();
        v.sort_unstable();
        v
    };
    for op in &task.ops {
        args.clear();
        args.extend(op.args.iter().map(|&x| match x {
            x if x == a => b,
            x if x == b => a,
            x => x,
        }));
        let image = *op_id.get(&(op.action, args.as_slice()))?;
        let other = &task.ops[image as usize];
        if mapped(&op.pre) != other.pre
            || mapped(&op.add) != other.add
            || mapped(&op.del) != other.del
        {
            return None;
        }
        ops.push(image);
    }
    Some((facts, ops))
}
