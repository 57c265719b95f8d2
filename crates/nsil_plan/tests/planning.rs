//! Every plan the planner returns is checked by the independent validator; unsolvable tasks
//! and time limits are reported as such.

use std::time::Duration;

use nsil_plan::benchmarks::*;
use nsil_plan::parse::{parse_domain, parse_problem};
use nsil_plan::{plan, validate, HeuristicKind, Options, PlanError, SearchMode};

fn solve(domain: &str, problem: &str, options: &Options) -> nsil_plan::Plan {
    let p = plan(domain, problem, options).unwrap_or_else(|e| panic!("no plan: {e}"));
    let d = parse_domain(domain).unwrap();
    let pr = parse_problem(problem, &d).unwrap();
    if let Err(e) = validate(&d, &pr, &p.steps) {
        panic!("invalid plan: {e}");
    }
    p
}

fn all_modes() -> Vec<Options> {
    let mut v = Vec::new();
    for search in [SearchMode::Ff, SearchMode::Gbfs] {
        for heuristic in [HeuristicKind::Ff, HeuristicKind::Add] {
            v.push(Options {
                search,
                heuristic: Some(heuristic),
                timeout: Some(Duration::from_secs(60)),
                max_states: None,
            });
        }
    }
    for heuristic in [HeuristicKind::LmCut, HeuristicKind::Max] {
        v.push(Options {
            search: SearchMode::Optimal,
            heuristic: Some(heuristic),
            timeout: Some(Duration::from_secs(60)),
            max_states: None,
        });
    }
    v
}

#[test]
fn added_goal_deletion_solves_blocksworld_without_a_long_plateau() {
    // Without added-goal deletion, hill-climbing on this task sat in one breadth-first
    // plateau for more than a minute; with it, it evaluates a few thousand states.
    let ehc = Options {
        search: SearchMode::Ehc,
        ..Options::default()
    };
    let p = solve(BLOCKSWORLD_DOMAIN, &blocksworld_problem(20, 1), &ehc);
    assert_eq!(p.search, "ehc+agd");
    assert!(p.stats.evaluated < 100_000, "{:?}", p.stats);
    // Along the goal agenda (towers bottom up), FF's search needs far fewer.
    let q = solve(BLOCKSWORLD_DOMAIN, &blocksworld_problem(20, 1), &ff());
    assert_eq!(q.search, "agenda");
    assert!(
        q.stats.evaluated * 5 < p.stats.evaluated,
        "{:?} {:?}",
        q.stats,
        p.stats
    );
}

#[test]
fn the_agenda_solves_every_blocksworld_40_task_tried() {
    // Hill-climbing on the whole goal took 85,000 to 825,000 evaluations on seeds 0-3 and
    // over two minutes on seed 4; the agenda's stages take hundreds.
    for seed in 0..10 {
        let p = solve(BLOCKSWORLD_DOMAIN, &blocksworld_problem(40, seed), &ff());
        assert_eq!(p.search, "agenda", "seed {seed}");
        assert!(p.stats.evaluated < 5_000, "seed {seed}: {:?}", p.stats);
    }
}

#[test]
fn the_portfolio_takes_the_search_that_needs_less_work() {
    // Small tasks are FF's within its head start; from Hanoi 10 on breadth-first search
    // wins, with shortest plans; blocksworld stays FF's.
    for n in 1..=8 {
        let p = solve(HANOI_DOMAIN, &hanoi_problem(n), &Options::default());
        assert_eq!(p.steps, solve(HANOI_DOMAIN, &hanoi_problem(n), &ff()).steps);
    }
    for n in [10, 11] {
        let p = solve(HANOI_DOMAIN, &hanoi_problem(n), &Options::default());
        assert_eq!(
            (p.search, p.steps.len()),
            ("bfs", (1 << n) - 1),
            "hanoi {n}"
        );
    }
    let p = solve(
        BLOCKSWORLD_DOMAIN,
        &blocksworld_problem(20, 1),
        &Options::default(),
    );
    assert_eq!(p.search, "agenda");
    assert_eq!(
        p.steps,
        solve(BLOCKSWORLD_DOMAIN, &blocksworld_problem(20, 1), &ff()).steps
    );
    // Where breadth-first search reaches its bound, FF's search goes on alone ...
    let bounded = Options {
        max_states: Some(50),
        ..Options::default()
    };
    let p = solve(HANOI_DOMAIN, &hanoi_problem(10), &bounded);
    assert_eq!((p.search, p.steps.len()), ("ehc", 1023));
    // ... and breadth-first search alone says it gave up, and why.
    let alone = Options {
        search: SearchMode::Bfs,
        ..bounded
    };
    match plan(HANOI_DOMAIN, &hanoi_problem(6), &alone) {
        Err(PlanError::Incomplete(why)) => assert!(why.contains("50 states"), "{why}"),
        other => panic!("{other:?}"),
    }
    let p = solve(
        HANOI_DOMAIN,
        &hanoi_problem(6),
        &Options {
            search: SearchMode::Bfs,
            ..ff()
        },
    );
    assert_eq!((p.search, p.steps.len()), ("bfs", 63));
}

fn ff() -> Options {
    Options {
        search: SearchMode::Ff,
        ..Options::default()
    }
}

#[test]
fn hanoi_plans_are_valid_and_optimal_with_ehc() {
    for n in 1..=7 {
        let p = solve(HANOI_DOMAIN, &hanoi_problem(n), &ff());
        assert_eq!(p.steps.len(), (1 << n) - 1, "hanoi {n}");
        // From 3 discs on, every useful move undoes a goal for a while: the agenda's first
        // stage gets stuck, added-goal deletion prunes the whole first plateau, and plain
        // hill-climbing finds the plan; two discs are one stage each.
        let expected = match n {
            1 => "ehc+agd",
            2 => "agenda",
            _ => "ehc",
        };
        assert_eq!(p.search, expected, "hanoi {n}");
    }
    for o in all_modes() {
        solve(HANOI_DOMAIN, &hanoi_problem(4), &o);
    }
}

#[test]
fn blocksworld_and_gripper_plans_are_valid() {
    for n in [3, 6, 10, 14] {
        for seed in 0..3 {
            solve(
                BLOCKSWORLD_DOMAIN,
                &blocksworld_problem(n, seed),
                &Options::default(),
            );
        }
    }
    for o in all_modes() {
        solve(BLOCKSWORLD_DOMAIN, &blocksworld_problem(6, 9), &o);
    }
    for balls in [1, 2, 5, 12] {
        let p = solve(GRIPPER_DOMAIN, &gripper_problem(balls), &Options::default());
        // Optimal: per trip two picks, a move and two drops (one of each for a lone ball),
        // plus a move back between trips: 3n - 1 steps for even n, 3n for odd n.
        let optimal = 3 * balls - usize::from(balls % 2 == 0);
        assert_eq!(p.steps.len(), optimal, "gripper {balls}");
    }
}

/// A kitchen-like domain with everything the learned domains use: typing, constants,
/// 0-ary predicates, negative preconditions and inequality.
const KITCHEN: &str = "
; a kitchen: bread must be cooked in the pot on the lit stove, then served
(define (domain Kitchen)
  (:requirements :strips :typing :negative-preconditions :equality)
  (:types place item - object  food vessel - item)
  (:constants pot - vessel stove - place)
  (:predicates (on ?x - item ?y - object) (stove-on) (cooked ?x - food))
  (:action MOVE
    :parameters (?x - item ?from - object ?to - object)
    :precondition (and (on ?x ?from) (not (= ?from ?to)) (not (= ?x ?to)))
    :effect (and (not (on ?x ?from)) (on ?x ?to)))
  (:action turn-on :parameters () :precondition (not (stove-on)) :effect (stove-on))
  (:action turn-off :parameters () :precondition (stove-on) :effect (not (stove-on)))
  (:action wait
    :parameters (?f - food)
    :precondition (and (stove-on) (on pot stove) (on ?f pot) (not (cooked ?f)))
    :effect (cooked ?f)))";

const KITCHEN_PROBLEM: &str = "
(define (problem serve) (:domain kitchen)
  (:objects bread - food table serving - place)
  (:init (on bread table) (on pot table))
  (:goal (and (cooked bread) (on bread serving) (not (stove-on)))))";

#[test]
fn negative_preconditions_equality_constants_and_nullary_predicates() {
    // The shortest plan: move pot, move bread, turn on, wait, move bread, turn off. Every
    // search finds it (the validator in `solve` has checked that it reaches the goal).
    for o in all_modes() {
        let p = solve(KITCHEN, KITCHEN_PROBLEM, &o);
        assert_eq!(p.steps.len(), 6, "{:?}", p.steps);
    }
}

#[test]
fn unsolvable_tasks_say_why() {
    // The goal atom is in no effect: it is static and false.
    let d = "(define (domain d) (:predicates (p) (q)) (:action a :parameters () :precondition (p) :effect (not (p))))";
    let pr = "(define (problem x) (:domain d) (:init (p)) (:goal (q)))";
    match plan(d, pr, &Options::default()) {
        Err(PlanError::Unsolvable(r)) => assert!(
            r.contains("(q) is false and no action can change it"),
            "{r}"
        ),
        other => panic!("expected unsolvable, got {other:?}"),
    }
    // The goal atom is added only by an action that relaxed reachability never enables.
    let d = "(define (domain d) (:predicates (p) (q) (r)) (:action a :parameters () :precondition (r) :effect (q)))";
    let pr = "(define (problem x) (:domain d) (:init (p)) (:goal (q)))";
    match plan(d, pr, &Options::default()) {
        Err(PlanError::Unsolvable(r)) => assert!(r.contains("goal (q) is unreachable"), "{r}"),
        other => panic!("expected unsolvable, got {other:?}"),
    }
    // Relaxed-reachable but not reachable: q needs p, and making q deletes p... then r needs both.
    let d = "(define (domain d) (:predicates (p) (q) (r))
        (:action a :parameters () :precondition (p) :effect (and (q) (not (p))))
        (:action b :parameters () :precondition (and (p) (q)) :effect (r)))";
    let pr = "(define (problem x) (:domain d) (:init (p)) (:goal (r)))";
    match plan(d, pr, &Options::default()) {
        Err(PlanError::Unsolvable(r)) => assert!(r.contains("exhausted"), "{r}"),
        other => panic!("expected unsolvable, got {other:?}"),
    }
    // Hanoi with an impossible goal: a larger disc on a smaller one.
    let pr = hanoi_problem(3).replace("(:goal (and", "(:goal (and (on d3 d1)");
    assert!(matches!(
        plan(HANOI_DOMAIN, &pr, &Options::default()),
        Err(PlanError::Unsolvable(_))
    ));
}

#[test]
fn time_limit_is_reported() {
    let o = Options {
        timeout: Some(Duration::from_millis(50)),
        ..Options::default()
    };
    match plan(HANOI_DOMAIN, &hanoi_problem(14), &o) {
        // Which stage the limit hits depends on the machine (and the build profile).
        Err(PlanError::Timeout {
            stage: "search",
            stats,
            ..
        }) => assert!(stats.evaluated > 0),
        Err(PlanError::Timeout {
            stage: "grounding", ..
        }) => {}
        other => panic!("expected a timeout, got {other:?}"),
    }
}

#[test]
fn empty_plan_when_the_goal_already_holds() {
    let pr = "(define (problem x) (:domain hanoi) (:objects peg1 d1) (:init (on d1 peg1) (clear d1)) (:goal (on d1 peg1)))";
    let p = solve(HANOI_DOMAIN, pr, &Options::default());
    assert!(p.steps.is_empty());
}

#[test]
fn validator_rejects_wrong_plans() {
    let d = parse_domain(HANOI_DOMAIN).unwrap();
    let pr = parse_problem(&hanoi_problem(2), &d).unwrap();
    let steps = nsil_plan::parse_plan("(move d2 peg1 peg3)\n").unwrap();
    let e = validate(&d, &pr, &steps).unwrap_err();
    assert_eq!(e.step, Some(0));
    assert!(
        e.to_string()
            .contains("precondition (clear d2) does not hold"),
        "{e}"
    );
    let steps =
        nsil_plan::parse_plan("; a comment\n0: (MOVE d1 d2 peg2)\n(move d2 peg1 peg3) ; ok\n")
            .unwrap();
    let e = validate(&d, &pr, &steps).unwrap_err();
    assert_eq!(e.step, None);
    assert!(e.reason.contains("goal (on d1 d2) does not hold"), "{e}");
    let steps = nsil_plan::parse_plan("(fly d1)").unwrap();
    assert!(validate(&d, &pr, &steps)
        .unwrap_err()
        .reason
        .contains("unknown action"));
    assert!(nsil_plan::parse_plan("move d1").is_err());
}

#[test]
fn planning_is_deterministic() {
    // Hash containers are seeded per instance: any hash-order dependence shows up here.
    for (d, p) in [
        (BLOCKSWORLD_DOMAIN, blocksworld_problem(12, 5)),
        (BLOCKSWORLD_DOMAIN, blocksworld_problem(16, 1)),
        (HANOI_DOMAIN, hanoi_problem(9)),
        (KITCHEN, KITCHEN_PROBLEM.to_owned()),
    ] {
        let first = solve(d, &p, &Options::default());
        for _ in 0..5 {
            let again = solve(d, &p, &Options::default());
            assert_eq!(again.steps, first.steps);
            assert_eq!(again.stats, first.stats);
        }
    }
}

#[test]
fn breadth_first_search_keeps_one_state_of_each_symmetric_pair() {
    use nsil_plan::search::symmetry::Symmetries;
    let task = |d: &str, p: &str| {
        let dd = parse_domain(d).unwrap();
        let pp = parse_problem(p, &dd).unwrap();
        nsil_plan::ground::ground(&dd, &pp, &nsil_plan::Limit::none())
            .ok()
            .unwrap()
    };
    // Hanoi: the two pegs the tower does not end on; its states number 3^n, half searched.
    let hanoi = task(HANOI_DOMAIN, &hanoi_problem(5));
    let sym = Symmetries::find(&hanoi, &nsil_plan::Limit::none()).expect("a symmetry");
    assert_eq!(sym.swaps, vec![("peg1".to_owned(), "peg2".to_owned())]);
    let alone = Options {
        search: SearchMode::Bfs,
        ..Options::default()
    };
    let p = solve(HANOI_DOMAIN, &hanoi_problem(5), &alone);
    assert_eq!(p.steps.len(), 31);
    assert!(p.stats.expanded < 3u64.pow(5) / 2 + 10, "{:?}", p.stats);
    // Random blocksworld goals tell every block apart: nothing to swap.
    let bw = task(BLOCKSWORLD_DOMAIN, &blocksworld_problem(8, 1));
    assert!(Symmetries::find(&bw, &nsil_plan::Limit::none()).is_none());
    // Gripper's balls all go to one room: disjoint pairs of them, at most three.
    let gripper = task(GRIPPER_DOMAIN, &gripper_problem(6));
    let sym = Symmetries::find(&gripper, &nsil_plan::Limit::none()).expect("symmetries");
    assert_eq!(sym.elements(), 8);
    let p = solve(GRIPPER_DOMAIN, &gripper_problem(6), &alone);
    assert_eq!(p.steps.len(), 17);
}
