//! Malformed or unsupported PDDL gives a positioned, plain-language error, never a panic.

use nsil_plan::benchmarks::HANOI_DOMAIN;
use nsil_plan::parse::{parse_domain, parse_problem};
use proptest::prelude::*;

fn domain_err(text: &str) -> (usize, usize, String) {
    let e = parse_domain(text).unwrap_err();
    (e.pos.line, e.pos.column, e.reason)
}

fn problem_err(text: &str) -> (usize, usize, String) {
    let d = parse_domain(HANOI_DOMAIN).unwrap();
    let e = parse_problem(text, &d).unwrap_err();
    (e.pos.line, e.pos.column, e.reason)
}

/// Expected error cases: input, (line, column), a fragment of the reason.
type Cases<'a> = &'a [(&'a str, (usize, usize), &'a str)];

/// Runs every case and reports all mismatches at once.
fn check(cases: Cases, err: fn(&str) -> (usize, usize, String)) {
    let mut bad = Vec::new();
    for (text, (line, col), reason) in cases {
        let (l, c, r) = err(text);
        if !r.contains(reason) || (l, c) != (*line, *col) {
            bad.push(format!("{text:?}\n   -> {l}:{c}: {r}"));
        }
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

#[test]
fn domain_errors() {
    let cases: Cases = &[
        ("(define (domain d)\n  (:predicates (p ?x))\n  (:action a :parameters (?x) :precondition (q ?x)))", (3, 46), "unknown predicate \"q\""),
        ("(define (domain d) (:predicates (p ?x))\n (:action a :parameters (?x) :effect (p ?x ?x)))", (2, 38), "takes 1 argument(s), given 2"),
        ("(define (domain d) (:types a - b) (:predicates (p ?x - c)))", (1, 56), "undefined type \"c\""),
        ("(define (domain d) (:predicates (p))\n (:action a :effect (p)\n", (2, 2), "never closed"),
        ("(define (domain d)))", (1, 20), "unexpected text after the closing parenthesis"),
        ("(define (domain d) (:predicates (p)))\n)", (2, 1), "unexpected text after"),
        ("(define (domain d) (:predicates (p) ))) ", (1, 39), "unexpected"),
        ("(define (domain d) (:predicates (p))\n (:action a :effect (p))\n (:action a :effect (p)))", (3, 2), "duplicate action \"a\" (first at line 2)"),
        ("(define (domain d) (:predicates (p ?x))\n (:action a :parameters (?x) :precondition (p ?y)))", (2, 47), "undefined variable ?y"),
        ("(define (domain d) (:requirements :strips :fluents))", (1, 43), "requirement :fluents is not supported"),
        ("(define (domain d) (:requirements :typo))", (1, 35), "unknown requirement"),
        ("(define (domain d) (:predicates (p)) (:action a :precondition (or (p) (p))))", (1, 63), "disjunction"),
        ("(define (domain d) (:predicates (p)) (:action a :effect (when (p) (p))))", (1, 57), "conditional effects"),
        ("(define (domain d) (:predicates (p) (p)))", (1, 37), "duplicate predicate"),
        ("(define (domain d) (:types a - b b - a))", (1, 28), "cycle"),
        ("(define (domain d) (:predicates (p)) (:action a :parameters (?x ?x) :effect (p)))", (1, 65), "duplicate parameter ?x"),
        ("(define (problem d))", (1, 9), "expected (domain NAME)"),
        ("", (1, 1), "empty input"),
        ("(define (domain d)) extra", (1, 21), "unexpected text after"),
        ("(DEFINE (DOMAIN d) (:PREDICATES (P)) (:ACTION a :effect (p)) (:functions (f)))", (1, 62), "numeric functions"),
    ];
    check(cases, domain_err);
}

#[test]
fn problem_errors() {
    let cases: Cases = &[
        ("(define (problem p) (:domain other) (:init) (:goal (and)))", (1, 30), "problem is for domain \"other\""),
        ("(define (problem p) (:domain hanoi) (:objects a)\n (:init (on a b)) (:goal (and)))", (2, 15), "unknown object \"b\""),
        ("(define (problem p) (:domain hanoi) (:objects a a) (:init) (:goal (and)))", (1, 49), "duplicate object \"a\""),
        ("(define (problem p) (:domain hanoi) (:objects a) (:init (not (on a a))) (:goal (and)))", (1, 57), "closed world"),
        ("(define (problem p) (:domain hanoi) (:objects a) (:init))", (1, 1), "missing (:goal"),
        ("(define (problem p) (:objects a) (:init) (:goal (on a a)))", (1, 1), "missing (:domain"),
        ("(define (problem p) (:domain hanoi) (:objects a - disc) (:init) (:goal (and)))", (1, 51), "undefined type \"disc\""),
        ("(define (problem p) (:domain hanoi) (:objects a) (:init) (:goal (on ?x a)))", (1, 69), "free variable ?x"),
        ("(define (problem p) (:domain hanoi) (:objects a) (:init) (:goal (and)) (:metric minimize (total-cost)))", (1, 72), "metrics are not supported"),
        // Each place is named for what it is: a variable in :init is not "in the goal".
        ("(define (problem p) (:domain hanoi) (:objects a)\n (:init (clear a) (on ?x a)) (:goal (and)))", (2, 23), "free variable ?x in :init"),
        ("(define (problem p) (:domain hanoi) (:objects a) (:init (and (clear a))) (:goal (and)))", (1, 57), "'and' is not allowed in :init"),
        ("(define (domain hanoi) (:predicates (p)))", (1, 9), "this is a domain, not a problem"),
    ];
    check(cases, problem_err);
}

#[test]
fn a_problem_given_as_the_domain_is_named() {
    let (line, column, reason) = domain_err(&nsil_plan::benchmarks::hanoi_problem(2));
    assert_eq!((line, column), (1, 9));
    assert!(
        reason.contains("this is a problem, not a domain"),
        "{reason}"
    );
}

#[test]
fn many_names_parse_in_linear_time() {
    // Declarations were found by scanning the ones before (quadratic: 40,000 predicates took
    // minutes); a chain of 40,000 types was walked from every type to check for cycles.
    let n = 40_000;
    let mut d = String::from("(define (domain big) (:requirements :strips :typing) (:types");
    for i in 1..n {
        d.push_str(&format!(" t{i} - t{}", i - 1));
    }
    d.push_str(" t0 - object) (:constants");
    for i in 0..n {
        d.push_str(&format!(" c{i}"));
    }
    d.push_str(") (:predicates");
    for i in 0..n {
        d.push_str(&format!(" (p{i} ?x - t0)"));
    }
    d.push_str(") (:action a :parameters (?x - t0) :precondition (and");
    for i in 0..n {
        d.push_str(&format!(" (p{i} ?x)"));
    }
    d.push_str(&format!(") :effect (p0 c{})))", n - 1));
    let dom = parse_domain(&d).unwrap();
    assert_eq!((dom.types.len(), dom.predicates.len()), (n + 1, n));
    assert_eq!(dom.actions[0].pre.len(), n);
    let deep = format!("t{}", n - 1);
    let mut p = String::from("(define (problem q) (:domain big) (:objects o - ");
    p.push_str(&deep);
    p.push_str(") (:init");
    for i in 0..n {
        p.push_str(&format!(" (p{i} o)"));
    }
    p.push_str(") (:goal (p0 c0)))");
    let prob = parse_problem(&p, &dom).unwrap();
    assert_eq!(prob.init.len(), n);
    // The deepest type is still an object of type t0 to the grounder.
    let plan = nsil_plan::plan(&d, &p, &Default::default()).unwrap_err();
    assert!(
        matches!(plan, nsil_plan::PlanError::Unsolvable(_)),
        "{plan}"
    );
}

#[test]
fn deep_nesting_is_an_error_not_a_stack_overflow() {
    let deep = format!(
        "(define (domain d) (:predicates (p)) (:action a :precondition {}(p){}))",
        "(and ".repeat(100_000),
        ")".repeat(100_000)
    );
    assert!(domain_err(&deep).2.contains("nested deeper"));
    let wide = format!(
        "(define (domain d) (:predicates {}))",
        "(p) ".repeat(200_000)
    );
    assert!(domain_err(&wide).2.contains("duplicate predicate"));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(3000))]

    #[test]
    fn mutated_domains_never_panic(
        cuts in prop::collection::vec((any::<prop::sample::Index>(), 0usize..5, "[()?a-z :-]{0,4}"), 1..4)
    ) {
        let mut doc = HANOI_DOMAIN.to_owned().into_bytes();
        for (at, delete, insert) in cuts {
            let i = at.index(doc.len() + 1);
            let end = (i + delete).min(doc.len());
            doc.splice(i..end, insert.bytes());
        }
        let text = String::from_utf8(doc).unwrap();
        match parse_domain(&text) {
            Ok(d) => {
                // Whatever parses must plan without panicking too.
                let _ = nsil_plan::plan_parsed(&d, &parse_problem(&nsil_plan::benchmarks::hanoi_problem(2).replace("hanoi", &d.name), &d).unwrap_or_else(|_| parse_problem("(define (problem p) (:domain x) (:goal (and)))", &d).unwrap_or(nsil_plan::pddl::Problem { name: String::new(), domain_name: d.name.clone(), objects: vec![], init: vec![], goal_pos: vec![], goal_neg: vec![], goal_satisfiable: true })), &nsil_plan::Options { timeout: Some(std::time::Duration::from_millis(200)), ..Default::default() }, std::time::Instant::now());
            }
            Err(e) => {
                prop_assert!(e.pos.line >= 1 && e.pos.column >= 1 && !e.reason.is_empty());
                let lines = text.split('\n').count();
                prop_assert!(e.pos.line <= lines, "line {} beyond {} lines", e.pos.line, lines);
            }
        }
    }
}
