//! FF's goal agenda (Koehler & Hoffmann 2000): goals ordered so that none is achieved before
//! one that could not be achieved afterwards without destroying it, and searched for in that
//! order, one stage at a time.
//!
//! Goal `b` comes before goal `a` when, in a state where `a` holds, `b` cannot be reached
//! without deleting `a`: relaxed reachability from every fact that can hold together with `a`
//! ([`Mutexes`]), through the operators that neither delete `a` nor need a fact exclusive
//! with it, misses `b`. Blocksworld's towers come out bottom up (with `(on a b)` achieved,
//! `b` cannot be picked up), Hanoi's likewise. The orderings' cycles are merged, and goals
//! of the same depth (the longest chain of orderings below them) form one stage.
//!
//! [`search`] then hill-climbs to the first stage's goals, from there to the first two
//! stages', and so on, each time on the task with that goal and the state reached as its
//! start. Each stage is a small problem whose relaxed plans do not hide that a tower must be
//! rebuilt; a stage that gets stuck abandons the agenda (the caller searches the whole goal).

use crate::limit::Limit;
use crate::mutex::Mutexes;
use crate::search::{ehc, Engine, Timeout};
use crate::state;
use crate::task::{FactId, Task};

/// The most facts a task may have for its agenda: the mutexes take a bit per pair of facts
/// (20,000 facts: 50 MB).
pub const MAX_FACTS: usize = 20_000;

/// The most work (goal pairs times facts and operators) the orderings may take: about a
/// second. A bigger task is searched on its whole goal at once.
pub const MAX_WORK: usize = 500_000_000;

/// The share of the time left that the orderings may take.
pub const ANALYSIS_SHARE: f64 = 0.5;

/// The goal agenda of `task`: its goals in stages, each to be achieved after the ones before
/// (a single stage where no ordering was found, or where the task is too big for the
/// orderings: [`MAX_FACTS`], [`MAX_WORK`]).
///
/// The orderings only speed the search up, so they get at most [`ANALYSIS_SHARE`] of the
/// time `limit` leaves: once that has passed the goal is one stage, and the search has the
/// rest of the time. `Err` once `limit` itself expires.
pub fn stages(task: &Task, limit: &Limit) -> Result<Vec<Vec<FactId>>, Timeout> {
    let goals = &task.goal;
    let work = goals.len() * goals.len() * (task.facts.len() + task.ops.len());
    if goals.len() < 2 || task.facts.len() > MAX_FACTS || work > MAX_WORK {
        return Ok(vec![goals.clone()]);
    }
    let analysis = limit.share(ANALYSIS_SHARE);
    let gave_up = || {
        if limit.expired() {
            Err(Timeout)
        } else {
            Ok(vec![goals.clone()])
        }
    };
    let Some(mutexes) = Mutexes::of(task, &analysis) else {
        return gave_up();
    };
    // before[i]: the goals ordered before goal i.
    let mut before: Vec<Vec<usize>> = vec![Vec::new(); goals.len()];
    let mut reach = Reach::new(task);
    for (i, &a) in goals.iter().enumerate() {
        for (j, &b) in goals.iter().enumerate() {
            if analysis.expired() {
                return gave_up();
            }
            if j != i && !reach.reaches(task, &mutexes, a, b) {
                before[i].push(j);
            }
        }
    }
    Ok(levels(goals, &before))
}

/// Goals grouped by depth in the ordering: cycles merged into one component (Tarjan's
/// strongly connected components), a component's depth one more than the deepest one ordered
/// before it.
fn levels(goals: &[FactId], before: &[Vec<usize>]) -> Vec<Vec<FactId>> {
    let comp = components(before);
    let count = comp.iter().copied().max().map_or(0, |c| c + 1);
    // Tarjan numbers a component only after every component it reaches, and edges point to
    // the goals that come first, so those have smaller numbers: one pass in number order.
    let mut depth = vec![0usize; count];
    let mut members: Vec<Vec<usize>> = vec![Vec::new(); count];
    for (i, &c) in comp.iter().enumerate() {
        members[c].push(i);
    }
    for c in 0..count {
        for &i in &members[c] {
            for &j in &before[i] {
                if comp[j] != c {
                    depth[c] = depth[c].max(depth[comp[j]] + 1);
                }
            }
        }
    }
    let top = depth.iter().copied().max().unwrap_or(0);
    let mut out: Vec<Vec<FactId>> = vec![Vec::new(); top + 1];
    for (i, &g) in goals.iter().enumerate() {
        out[depth[comp[i]]].push(g);
    }
    for stage in &mut out {
        stage.sort_unstable();
    }
    out
}

/// Tarjan's strongly connected components of the graph `edges` (iterative): each node's
/// component, numbered so that a component comes after every component it has edges to.
fn components(edges: &[Vec<usize>]) -> Vec<usize> {
    let n = edges.len();
    const NONE: usize = usize::MAX;
    let (mut index, mut low, mut comp) = (vec![NONE; n], vec![0; n], vec![NONE; n]);
    let (mut on_stack, mut stack) = (vec![false; n], Vec::new());
    let (mut next, mut count) = (0, 0);
    for root in 0..n {
        if index[root] != NONE {
            continue;
        }
        let mut calls = vec![(root, 0usize)];
        index[root] = next;
        low[root] = next;
        next += 1;
        stack.push(root);
        on_stack[root] = true;
        while let Some(&(v, k)) = calls.last() {
            if let Some(&w) = edges[v].get(k) {
                if let Some(top) = calls.last_mut() {
                    top.1 += 1;
                }
                if index[w] == NONE {
                    index[w] = next;
                    low[w] = next;
                    next += 1;
                    stack.push(w);
                    on_stack[w] = true;
                    calls.push((w, 0));
                } else if on_stack[w] {
                    low[v] = low[v].min(index[w]);
                }
                continue;
            }
            calls.pop();
            if let Some(&(u, _)) = calls.last() {
                low[u] = low[u].min(low[v]);
            }
            if low[v] == index[v] {
                while let Some(w) = stack.pop() {
                    on_stack[w] = false;
                    comp[w] = count;
                    if w == v {
                        break;
                    }
                }
                count += 1;
            }
        }
    }
    comp
}

/// Relaxed reachability with one fact kept: scratch reused for every goal.
struct Reach {
    reached: Vec<bool>,
    missing: Vec<u32>,
    /// Operators by precondition.
    users: Vec<Vec<u32>>,
    queue: Vec<FactId>,
}

impl Reach {
    fn new(task: &Task) -> Self {
        let mut users = vec![Vec::new(); task.facts.len()];
        for (o, op) in task.ops.iter().enumerate() {
            for &p in &op.pre {
                users[p as usize].push(o as u32);
            }
        }
        Reach {
            reached: vec![false; task.facts.len()],
            missing: vec![0; task.ops.len()],
            users,
            queue: Vec::new(),
        }
    }

    /// Whether `b` is relaxed-reachable, without deleting `a`, from a state where `a` has
    /// just been achieved and `b` does not hold: from every other fact that can hold with
    /// `a`, through the operators that can apply while `a` holds.
    fn reaches(&mut self, task: &Task, mutexes: &Mutexes, a: FactId, b: FactId) -> bool {
        if mutexes.exclusive(a, b) {
            return true; // never both: no order between them helps
        }
        self.queue.clear();
        for (f, r) in self.reached.iter_mut().enumerate() {
            let f = f as FactId;
            *r = f != b && mutexes.reachable(f) && !mutexes.exclusive(f, a);
            if *r {
                self.queue.push(f);
            }
        }
        for (o, op) in task.ops.iter().enumerate() {
            let usable = op.del.binary_search(&a).is_err()
                && op.pre.iter().all(|&p| !mutexes.exclusive(p, a));
            // An unusable operator never fires: one precondition more than it has.
            self.missing[o] = op.pre.len() as u32 + u32::from(!usable);
            if self.missing[o] == 0 {
                for &f in &op.add {
                    if f == b {
                        return true;
                    }
                    if !self.reached[f as usize] {
                        self.reached[f as usize] = true;
                        self.queue.push(f);
                    }
                }
            }
        }
        while let Some(f) = self.queue.pop() {
            for &o in &self.users[f as usize] {
                let m = &mut self.missing[o as usize];
                *m -= 1;
                if *m == 0 {
                    for &g in &task.ops[o as usize].add {
                        if g == b {
                            return true;
                        }
                        if !self.reached[g as usize] {
                            self.reached[g as usize] = true;
                            self.queue.push(g);
                        }
                    }
                }
            }
        }
        false
    }
}

/// Hill-climbing along the agenda `stages` from `engine`'s initial state: a plan for the
/// whole goal, or `None` where a stage got stuck (with and without added-goal deletion).
/// The stages' work is added to `engine`'s statistics (and published, for a race).
pub(crate) fn search(
    engine: &mut Engine,
    stages: &[Vec<FactId>],
) -> Result<Option<Vec<u32>>, Timeout> {
    let task = engine.task;
    let mut cur = engine.initial();
    let mut plan = Vec::new();
    // One copy of the task for every stage: its start and goal change, nothing else.
    let mut sub = Task {
        facts: task.facts.clone(),
        complement: task.complement.clone(),
        ops: task.ops.clone(),
        op_names: Vec::new(),
        init: Vec::new(),
        goal: Vec::new(),
    };
    for stage in stages {
        sub.goal.extend_from_slice(stage);
        sub.goal.sort_unstable();
        if state::covers(&cur, &state::from_facts(task.words(), &sub.goal)) {
            continue;
        }
        sub.init = (0..task.facts.len() as FactId)
            .filter(|&f| state::has(&cur, f))
            .collect();
        let found = {
            let mut part = engine.part(&sub)?;
            let found = match ehc::search(&mut part, true) {
                Ok(None) => ehc::search(&mut part, false),
                other => other,
            };
            // The stage's work counts even when the limit stopped it (a timeout reports it).
            engine.absorb(&part);
            found?
        };
        let Some(steps) = found else {
            return Ok(None);
        };
        let mut next = Vec::with_capacity(cur.len());
        for &o in &steps {
            engine.apply(&cur, o, &mut next);
            std::mem::swap(&mut cur, &mut next);
        }
        plan.extend(steps);
    }
    Ok(Some(plan))
}
