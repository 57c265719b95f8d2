//! Enforced hill-climbing (Hoffmann & Nebel 2001): from the current state, breadth-first
//! search over helpful actions until a state with a strictly better heuristic value appears,
//! commit to the path there, and repeat until the goal. The breadth-first visited set starts
//! afresh after each improvement. Incomplete: it fails when a breadth-first search exhausts
//! its helpful successors; the planner then falls back to complete best-first search.
//!
//! The breadth-first search expands its queue in batches (1 state, then 2, 4, ... up to
//! [`MAX_BATCH`]) and evaluates each batch's new successors together, on all cores. The first
//! improving successor in generation order is taken, exactly as one at a time would take it,
//! so plans do not depend on the batch size or the number of threads; the price is a few
//! evaluations past the improving state in its batch.

use std::collections::VecDeque;

use super::{path, Engine, Timeout};
use crate::state::Registry;

/// Most states expanded per batch.
pub const MAX_BATCH: usize = 256;

/// A plan (operator indices) from the initial state, or `None` if hill-climbing got stuck.
///
/// With `goal_deletion`, FF's added-goal deletion prunes successors whose relaxed plan
/// undoes a goal the step into them just achieved.
pub fn search(engine: &mut Engine, goal_deletion: bool) -> Result<Option<Vec<u32>>, Timeout> {
    let words = engine.task.words();
    let mut cur = engine.initial();
    let mut helpful = Vec::new();
    let Some(mut h) = engine.evaluate(&cur, Some(&mut helpful))? else {
        return Ok(None);
    };
    let mut plan = Vec::new();
    let mut reg = Registry::new(words);
    let mut parents: Vec<(u32, u32)> = Vec::new();
    // Helpful actions of each state of the current breadth-first search, in one arena.
    let mut arena: Vec<u32> = Vec::new();
    let mut span: Vec<(u32, u32)> = Vec::new();
    let mut queue: VecDeque<u32> = VecDeque::new();
    let mut succ = Vec::with_capacity(words);
    // The batch: new successor ids and their states back to back, then their evaluations.
    let mut batch_ids: Vec<u32> = Vec::new();
    let mut batch_ops: Vec<u32> = Vec::new();
    let mut batch_states: Vec<u64> = Vec::new();
    let mut values = Vec::new();
    let mut batch_helpful: Vec<Vec<u32>> = Vec::new();
    // States can have millions of helpful successors: generating them asks the limit too.
    let limit = engine.limit().clone();
    let mut ticker = limit.ticker();
    while h > 0 {
        reg.clear();
        parents.clear();
        arena.clear();
        span.clear();
        queue.clear();
        reg.insert(&cur);
        parents.push((0, u32::MAX));
        span.push((0, helpful.len() as u32));
        arena.extend_from_slice(&helpful);
        queue.push_back(0);
        let mut found = None;
        let mut batch = 1;
        let mut slice = 1;
        while found.is_none() && !queue.is_empty() {
            batch_ids.clear();
            batch_ops.clear();
            batch_states.clear();
            for _ in 0..batch {
                let Some(s) = queue.pop_front() else { break };
                engine.stats.expanded += 1;
                let (start, len) = span[s as usize];
                for k in start..start + len {
                    if ticker.tick() {
                        return Err(Timeout);
                    }
                    let o = arena[k as usize];
                    engine.apply(reg.get(s), o, &mut succ);
                    engine.stats.generated += 1;
                    let (id, new) = reg.insert(&succ);
                    if new {
                        parents.push((s, o));
                        batch_ids.push(id);
                        batch_ops.push(o);
                        batch_states.extend_from_slice(&succ);
                    }
                }
            }
            batch = (batch * 2).min(MAX_BATCH);
            // Evaluate the batch in slices of growing size and stop at the first slice with
            // an improving state: when the very first successors improve (most steps outside
            // big plateaus), their siblings are never evaluated.
            let n = batch_ids.len();
            values.clear();
            values.resize(n, None);
            if batch_helpful.len() < n {
                batch_helpful.resize_with(n, Vec::new);
            }
            let mut lo = 0;
            while lo < n && found.is_none() {
                let hi = (lo + slice).min(n);
                slice = (slice * 2).min(MAX_BATCH);
                engine.evaluate_batch(
                    &batch_states[lo * words..hi * words],
                    hi - lo,
                    goal_deletion.then_some(&batch_ops[lo..hi]),
                    &mut values[lo..hi],
                    &mut batch_helpful[lo..hi],
                )?;
                for i in lo..hi {
                    let id = batch_ids[i];
                    debug_assert_eq!(span.len(), id as usize);
                    let start = arena.len() as u32;
                    match values[i] {
                        Some(hv) if hv < h => {
                            found = Some((id, hv, i));
                            break;
                        }
                        Some(_) => {
                            arena.extend_from_slice(&batch_helpful[i]);
                            span.push((start, batch_helpful[i].len() as u32));
                            queue.push_back(id);
                        }
                        None => span.push((start, 0)), // dead end: never expanded
                    }
                }
                lo = hi;
            }
        }
        let Some((id, hv, i)) = found else {
            return Ok(None);
        };
        plan.extend(path(&parents, id));
        cur.clear();
        cur.extend_from_slice(reg.get(id));
        std::mem::swap(&mut helpful, &mut batch_helpful[i]);
        h = hv;
    }
    Ok(Some(plan))
}
