//! Greedy best-first search with lazy evaluation and preferred operators (as in Fast
//! Downward's lazy greedy search, the search behind LAMA's first iteration).
//!
//! Successors enter the open lists with their parent's heuristic value and are evaluated
//! only when taken out, which saves one evaluation per generated-but-never-expanded state.
//! Successors reached by a helpful action of their parent also enter a second, preferred
//! list; the search alternates between the lists, taking from the preferred one 1,000 extra
//! times whenever the best heuristic value improves. Every successor is in the first list, so
//! the search is complete: when it ends without a plan, none exists. Ties break first in,
//! first out.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use super::{path, Engine, Outcome, Timeout};
use crate::state::Registry;

/// Extra turns the preferred list gets when the heuristic improves.
const BOOST: i64 = 1000;

/// An open-list entry: (priority h, insertion order, parent state, operator).
type Entry = Reverse<(u32, u64, u32, u32)>;

/// Runs the search from the initial state.
pub fn search(engine: &mut Engine) -> Result<Outcome, Timeout> {
    let words = engine.task.words();
    let init = engine.initial();
    if engine.is_goal(&init) {
        return Ok(Outcome::Plan(Vec::new()));
    }
    let mut helpful = Vec::new();
    let Some(h0) = engine.evaluate(&init, Some(&mut helpful))? else {
        return Ok(Outcome::DeadEnd);
    };
    let mut reg = Registry::new(words);
    reg.insert(&init);
    let mut parents: Vec<(u32, u32)> = vec![(0, u32::MAX)];
    let mut open: [BinaryHeap<Entry>; 2] = [BinaryHeap::new(), BinaryHeap::new()];
    // Lower priority is served first; each serve costs one.
    let mut priority: [i64; 2] = [0, 0];
    let mut seq = 0u64;
    let mut best = h0;
    let mut ops = Vec::new();
    let mut is_helpful = vec![false; engine.task.ops.len()];
    let mut succ = Vec::with_capacity(words);
    let mut cur = Vec::with_capacity(words);

    let mut push_successors = |engine: &mut Engine,
                               open: &mut [BinaryHeap<Entry>; 2],
                               id: u32,
                               state: &[u64],
                               h: u32,
                               helpful: &[u32],
                               seq: &mut u64,
                               ops: &mut Vec<u32>| {
        engine.stats.expanded += 1;
        engine.applicable(state, ops);
        for &o in helpful {
            is_helpful[o as usize] = true;
        }
        for &o in ops.iter() {
            *seq += 1;
            open[0].push(Reverse((h, *seq, id, o)));
            if is_helpful[o as usize] {
                open[1].push(Reverse((h, *seq, id, o)));
            }
        }
        for &o in helpful {
            is_helpful[o as usize] = false;
        }
    };
    push_successors(
        engine, &mut open, 0, &init, h0, &helpful, &mut seq, &mut ops,
    );

    // Duplicates are skipped without an evaluation (which asks the limit): ask here as well.
    let limit = engine.limit().clone();
    let mut ticker = limit.ticker();
    loop {
        if ticker.tick() {
            return Err(Timeout);
        }
        let which = match (open[0].is_empty(), open[1].is_empty()) {
            (true, true) => break,
            (false, true) => 0,
            (true, false) => 1,
            (false, false) => usize::from(priority[1] < priority[0]),
        };
        priority[which] += 1;
        let Reverse((_, _, parent, o)) = open[which].pop().expect("non-empty");
        cur.clear();
        cur.extend_from_slice(reg.get(parent));
        engine.apply(&cur, o, &mut succ);
        engine.stats.generated += 1;
        let (id, new) = reg.insert(&succ);
        if !new {
            continue;
        }
        parents.push((parent, o));
        if engine.is_goal(&succ) {
            return Ok(Outcome::Plan(path(&parents, id)));
        }
        let Some(h) = engine.evaluate(&succ, Some(&mut helpful))? else {
            continue;
        };
        if h < best {
            best = h;
            priority[1] -= BOOST;
        }
        std::mem::swap(&mut cur, &mut succ);
        push_successors(engine, &mut open, id, &cur, h, &helpful, &mut seq, &mut ops);
    }
    Ok(Outcome::Exhausted { states: reg.len() })
}
