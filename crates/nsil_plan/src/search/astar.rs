//! A*: optimal plans (fewest operators) under an admissible heuristic (LM-cut or h_max).
//!
//! States are evaluated once, when first generated, and their value is kept. The goal is
//! tested when a state is expanded, which with an admissible heuristic makes the first goal
//! expanded an optimal one. LM-cut is admissible but not consistent, so a state reached
//! again by a shorter path is reopened. Among equal `g + h`, the state with the smaller `h`
//! (the one nearer the goal by the estimate) goes first, then the newer one: on plateaus of
//! equal `f` this dives instead of expanding the whole layer.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use super::{path, Engine, Outcome, Timeout};
use crate::heuristic::Value;
use crate::state::Registry;

/// An open-list entry, smallest first: (f, h, newest first, g, state).
type Entry = Reverse<(u32, u32, Reverse<u64>, u32, u32)>;

/// Runs A* from the initial state with the engine's heuristic, which must be admissible.
pub fn search(engine: &mut Engine) -> Result<Outcome, Timeout> {
    let words = engine.task.words();
    let init = engine.initial();
    let Some(h0) = engine.evaluate(&init, None)? else {
        return Ok(Outcome::DeadEnd);
    };
    let mut reg = Registry::new(words);
    reg.insert(&init);
    // Per state: best known g, cached h, and the (parent, operator) of the best path.
    let mut g: Vec<u32> = vec![0];
    let mut h: Vec<Value> = vec![Some(h0)];
    let mut parents: Vec<(u32, u32)> = vec![(0, u32::MAX)];
    let mut open: BinaryHeap<Entry> = BinaryHeap::new();
    let mut seq = 0u64;
    open.push(Reverse((h0, h0, Reverse(seq), 0, 0)));
    let (mut ops, mut cur, mut succ) = (Vec::new(), Vec::with_capacity(words), Vec::new());
    let limit = engine.limit().clone();
    let mut ticker = limit.ticker();
    while let Some(Reverse((_, _, _, gs, id))) = open.pop() {
        if ticker.tick() {
            return Err(Timeout);
        }
        if gs > g[id as usize] {
            continue; // a shorter path to this state was found after this entry was pushed
        }
        cur.clear();
        cur.extend_from_slice(reg.get(id));
        if engine.is_goal(&cur) {
            return Ok(Outcome::Plan(path(&parents, id)));
        }
        engine.stats.expanded += 1;
        engine.applicable(&cur, &mut ops);
        let gn = gs + 1;
        for &o in &ops {
            engine.apply(&cur, o, &mut succ);
            engine.stats.generated += 1;
            let (sid, new) = reg.insert(&succ);
            let s = sid as usize;
            if new {
                g.push(gn);
                parents.push((id, o));
                h.push(engine.evaluate(&succ, None)?);
            } else if gn < g[s] {
                g[s] = gn;
                parents[s] = (id, o);
            } else {
                continue;
            }
            if let Some(hs) = h[s] {
                seq += 1;
                open.push(Reverse((gn.saturating_add(hs), hs, Reverse(seq), gn, sid)));
            }
        }
    }
    Ok(Outcome::Exhausted { states: reg.len() })
}
