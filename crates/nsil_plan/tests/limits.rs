//! One limit bounds the whole call: tasks built to stall each stage (a grounding with nine
//! free parameters whose bindings are nearly all rejected, or nearly all accepted; thousands
//! of objects) stop soon after the deadline or a cancel, and no timeout value panics.
//! Bounds here are generous on purpose (the 1 s promise is measured by a script).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use nsil_plan::benchmarks::{hanoi_problem, HANOI_DOMAIN};
use nsil_plan::parse::{parse_domain, parse_problem};
use nsil_plan::{plan, plan_within, state_space, Limit, Options, PlanError, StateSpaceError};

/// A domain whose one action has `params` parameters, only the first constrained by a
/// precondition; `reject` adds an equality that rejects all but 1 in `objects` bindings of
/// the last parameter (so bindings are visited by the billion but few are kept).
fn nasty(params: usize, objects: usize, reject: bool) -> (String, String) {
    let vars: Vec<String> = (0..params).map(|i| format!("?v{i}")).collect();
    let eq = if reject {
        format!("(= ?v{} ?v0)", params - 1)
    } else {
        String::new()
    };
    let domain = format!(
        "(define (domain nasty) (:requirements :strips :equality)
           (:predicates (p ?x) (q ?x))
           (:action a :parameters ({}) :precondition (and (p ?v0) {eq}) :effect (q ?v0)))",
        vars.join(" ")
    );
    let objs: Vec<String> = (0..objects).map(|i| format!("o{i}")).collect();
    let problem = format!(
        "(define (problem n) (:domain nasty) (:objects {}) (:init (p o0)) (:goal (q o1)))",
        objs.join(" ")
    );
    (domain, problem)
}

fn timed(o: &Options, d: &str, p: &str) -> (Result<nsil_plan::Plan, PlanError>, Duration) {
    let t = Instant::now();
    let r = plan(d, p, o);
    (r, t.elapsed())
}

#[test]
fn grounding_nine_free_parameters_stops_at_the_deadline() {
    let o = Options {
        timeout: Some(Duration::from_millis(300)),
        ..Options::default()
    };
    for reject in [true, false] {
        let (d, p) = nasty(9, 30, reject);
        let (r, took) = timed(&o, &d, &p);
        match r {
            Err(PlanError::Timeout {
                stage: "grounding",
                seconds,
                ..
            }) => assert_eq!(seconds, 0.3),
            other => panic!("reject={reject}: expected a grounding timeout, got {other:?}"),
        }
        assert!(took < Duration::from_secs(10), "reject={reject}: {took:?}");
    }
}

#[test]
fn a_cancel_flag_stops_search_from_another_thread() {
    let flag = Arc::new(AtomicBool::new(false));
    let limit = Limit::none().with_cancel(flag.clone());
    let raiser = {
        let flag = flag.clone();
        std::thread::spawn(move || {
            std::thread::sleep(Duration::from_millis(300));
            flag.store(true, Ordering::Relaxed);
        })
    };
    let t = Instant::now();
    let r = plan_within(
        HANOI_DOMAIN,
        &hanoi_problem(16),
        &Options::default(),
        &limit,
    );
    raiser.join().unwrap();
    assert!(matches!(r, Err(PlanError::Timeout { .. })), "{r:?}");
    assert!(limit.cancelled());
    assert!(t.elapsed() < Duration::from_secs(10), "{:?}", t.elapsed());
}

#[test]
fn huge_timeouts_are_no_limit_not_a_panic() {
    for t in [Duration::MAX, Duration::from_secs(u64::MAX / 2)] {
        let o = Options {
            timeout: Some(t),
            ..Options::default()
        };
        let p = plan(HANOI_DOMAIN, &hanoi_problem(3), &o).unwrap();
        assert_eq!(p.steps.len(), 7);
    }
    // An expired limit stops at the first check, after parsing.
    let expired = Limit::after(Instant::now(), Some(Duration::ZERO));
    match plan_within(
        HANOI_DOMAIN,
        &hanoi_problem(3),
        &Options::default(),
        &expired,
    ) {
        Err(PlanError::Timeout {
            stage: "parsing", ..
        }) => {}
        other => panic!("expected a timeout after parsing, got {other:?}"),
    }
}

#[test]
fn state_space_obeys_its_limit_in_grounding_and_enumeration() {
    let (d, p) = nasty(9, 30, true);
    let dom = parse_domain(&d).unwrap();
    let prob = parse_problem(&p, &dom).unwrap();
    let limit = Limit::after(Instant::now(), Some(Duration::from_millis(200)));
    let t = Instant::now();
    assert_eq!(
        state_space(&dom, &prob, 1_000_000, &limit),
        Err(StateSpaceError::Timeout)
    );
    assert!(t.elapsed() < Duration::from_secs(10));
    // Hanoi with 12 discs has 531,441 states: enumeration, not grounding, hits the limit.
    let dom = parse_domain(HANOI_DOMAIN).unwrap();
    let prob = parse_problem(&hanoi_problem(12), &dom).unwrap();
    let limit = Limit::after(Instant::now(), Some(Duration::from_millis(300)));
    assert_eq!(
        state_space(&dom, &prob, 10_000_000, &limit),
        Err(StateSpaceError::Timeout)
    );
}

#[test]
fn thousands_of_objects_stop_at_the_deadline() {
    // 3,000 blocks: 9 million (on x y) atoms and stack operators to ground.
    let d = nsil_plan::benchmarks::BLOCKSWORLD_DOMAIN;
    let p = nsil_plan::benchmarks::blocksworld_problem(3_000, 1);
    let o = Options {
        timeout: Some(Duration::from_millis(500)),
        ..Options::default()
    };
    let (r, took) = timed(&o, d, &p);
    assert!(matches!(r, Err(PlanError::Timeout { .. })), "{r:?}");
    assert!(took < Duration::from_secs(10), "{took:?}");
}
