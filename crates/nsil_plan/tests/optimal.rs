//! Optimal search: A*'s plans are as short as breadth-first search over the whole state space
//! says they can be, and its heuristics never overestimate the true distance to the goal.

use std::collections::VecDeque;
use std::time::Duration;

use nsil_plan::benchmarks::*;
use nsil_plan::ground::ground;
use nsil_plan::parse::{parse_domain, parse_problem};
use nsil_plan::search::Engine;
use nsil_plan::state::Registry;
use nsil_plan::{plan, validate, HeuristicKind, Limit, Options, PlanError, SearchMode};

fn optimal(heuristic: HeuristicKind) -> Options {
    Options {
        search: SearchMode::Optimal,
        heuristic: Some(heuristic),
        timeout: Some(Duration::from_secs(60)),
        max_states: None,
    }
}

/// Every reachable state of a task, the operators between them and each state's true
/// distance to the goal (`None`: the goal is unreachable from it), by breadth-first search
/// forward and then backward from the goal states.
struct Truth {
    states: Vec<Vec<u64>>,
    distance: Vec<Option<u32>>,
}

fn truth(engine: &mut Engine) -> Truth {
    let mut reg = Registry::new(engine.task.words());
    let init = engine.initial();
    reg.insert(&init);
    let mut states = vec![init];
    let mut back: Vec<Vec<usize>> = vec![Vec::new()];
    let (mut ops, mut succ) = (Vec::new(), Vec::new());
    let mut i = 0;
    while i < states.len() {
        let s = states[i].clone();
        engine.applicable(&s, &mut ops);
        for &o in &ops.clone() {
            engine.apply(&s, o, &mut succ);
            let (id, new) = reg.insert(&succ);
            if new {
                states.push(succ.clone());
                back.push(Vec::new());
            }
            back[id as usize].push(i);
        }
        i += 1;
    }
    let mut distance = vec![None; states.len()];
    let mut queue = VecDeque::new();
    for (k, s) in states.iter().enumerate() {
        if engine.is_goal(s) {
            distance[k] = Some(0);
            queue.push_back(k);
        }
    }
    while let Some(k) = queue.pop_front() {
        let d = distance[k].expect("queued states have a distance") + 1;
        for &p in &back[k] {
            if distance[p].is_none() {
                distance[p] = Some(d);
                queue.push_back(p);
            }
        }
    }
    Truth { states, distance }
}

/// Small tasks with interesting structure: goals built in order, goals undone on the way,
/// negative preconditions and constants, an unreachable corner.
fn tasks() -> Vec<(String, &'static str, String)> {
    let mut v = Vec::new();
    for n in 1..=4 {
        v.push((format!("hanoi {n}"), HANOI_DOMAIN, hanoi_problem(n)));
    }
    for n in [3, 4, 5] {
        for seed in 0..3 {
            v.push((
                format!("blocksworld {n} seed {seed}"),
                BLOCKSWORLD_DOMAIN,
                blocksworld_problem(n, seed),
            ));
        }
    }
    for balls in [1, 2, 3] {
        v.push((
            format!("gripper {balls}"),
            GRIPPER_DOMAIN,
            gripper_problem(balls),
        ));
    }
    v
}

#[test]
fn astar_plans_are_as_short_as_the_state_space_allows() {
    for (name, d_text, p_text) in tasks() {
        let d = parse_domain(d_text).unwrap();
        let p = parse_problem(&p_text, &d).unwrap();
        let task = ground(&d, &p, &Limit::none()).unwrap();
        let mut engine = Engine::new(&task, HeuristicKind::Ff, &Limit::none()).unwrap();
        let shortest = truth(&mut engine).distance[0].expect("every task here is solvable");
        for h in [HeuristicKind::LmCut, HeuristicKind::Max] {
            let found = plan(d_text, &p_text, &optimal(h)).unwrap();
            assert_eq!(found.search, "astar");
            assert_eq!(found.steps.len(), shortest as usize, "{name}, {h:?}");
            validate(&d, &p, &found.steps).unwrap_or_else(|e| panic!("{name}: {e}"));
        }
    }
}

#[test]
fn lmcut_lies_between_hmax_and_the_true_distance_in_every_state() {
    for (name, d_text, p_text) in tasks() {
        let d = parse_domain(d_text).unwrap();
        let p = parse_problem(&p_text, &d).unwrap();
        let task = ground(&d, &p, &Limit::none()).unwrap();
        let mut lmcut = Engine::new(&task, HeuristicKind::LmCut, &Limit::none()).unwrap();
        let mut hmax = Engine::new(&task, HeuristicKind::Max, &Limit::none()).unwrap();
        let t = truth(&mut lmcut);
        let mut tighter = 0;
        for (s, dist) in t.states.iter().zip(&t.distance) {
            let l = lmcut.evaluate(s, None).unwrap();
            let m = hmax.evaluate(s, None).unwrap();
            match (l, m, dist) {
                (Some(l), Some(m), Some(dist)) => {
                    assert!(
                        m <= l && l <= *dist,
                        "{name}: h_max {m}, LM-cut {l}, true {dist}"
                    );
                    tighter += usize::from(l > m);
                }
                // A dead end for both is fine when the goal really is unreachable.
                (None, None, None) => {}
                // Some goal states are still relaxed-reachable: a heuristic may be finite.
                (Some(_), Some(_), None) => {}
                other => panic!("{name}: LM-cut and h_max disagree on a dead end: {other:?}"),
            }
            if *dist == Some(0) {
                assert_eq!(
                    (l, m),
                    (Some(0), Some(0)),
                    "{name}: goal states cost nothing"
                );
            }
        }
        // On anything but the one-disc tower, LM-cut must say more than h_max somewhere.
        if name != "hanoi 1" && name != "gripper 1" {
            assert!(tighter > 0, "{name}: LM-cut never above h_max");
        }
    }
}

#[test]
fn optimal_search_beats_hill_climbing_where_hill_climbing_detours() {
    // Across these blocksworld tasks the FF search's plans are at least as long as A*'s,
    // and at least one is strictly longer: the reason to offer optimal search at all.
    let mut longer = 0;
    for seed in 0..8 {
        let p = blocksworld_problem(6, seed);
        let ff = plan(BLOCKSWORLD_DOMAIN, &p, &Options::default()).unwrap();
        let best = plan(BLOCKSWORLD_DOMAIN, &p, &optimal(HeuristicKind::LmCut)).unwrap();
        assert!(best.steps.len() <= ff.steps.len(), "seed {seed}");
        longer += usize::from(best.steps.len() < ff.steps.len());
    }
    assert!(
        longer > 0,
        "hill-climbing found optimal plans on every task"
    );
}

#[test]
fn optimal_search_takes_only_admissible_heuristics() {
    for h in [HeuristicKind::Ff, HeuristicKind::Add] {
        match plan(HANOI_DOMAIN, &hanoi_problem(2), &optimal(h)) {
            Err(PlanError::Options(r)) => assert!(r.contains("admissible"), "{r}"),
            other => panic!("expected an options error, got {other:?}"),
        }
    }
    // Without a heuristic named, optimal search picks LM-cut.
    let o = Options {
        search: SearchMode::Optimal,
        ..Options::default()
    };
    assert_eq!(
        plan(HANOI_DOMAIN, &hanoi_problem(3), &o)
            .unwrap()
            .steps
            .len(),
        7
    );
}

#[test]
fn optimal_search_reports_unsolvable_tasks_and_time_limits() {
    // Relaxed-reachable but not reachable: the whole space is searched.
    let d = "(define (domain d) (:predicates (p) (q) (r))
        (:action a :parameters () :precondition (p) :effect (and (q) (not (p))))
        (:action b :parameters () :precondition (and (p) (q)) :effect (r)))";
    let pr = "(define (problem x) (:domain d) (:init (p)) (:goal (r)))";
    match plan(d, pr, &optimal(HeuristicKind::LmCut)) {
        Err(PlanError::Unsolvable(r)) => assert!(r.contains("exhausted"), "{r}"),
        other => panic!("expected unsolvable, got {other:?}"),
    }
    let o = Options {
        timeout: Some(Duration::from_millis(100)),
        ..optimal(HeuristicKind::LmCut)
    };
    match plan(HANOI_DOMAIN, &hanoi_problem(14), &o) {
        Err(PlanError::Timeout { stage, .. }) => assert!(stage == "search" || stage == "grounding"),
        other => panic!("expected a timeout, got {other:?}"),
    }
}
