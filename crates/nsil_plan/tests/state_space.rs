//! The explicit state space: sizes known in closed form, goal marks, limits.

use nsil_plan::benchmarks::*;
use nsil_plan::parse::{parse_domain, parse_problem};
use nsil_plan::{state_space, StateSpace, StateSpaceError};

fn space(domain: &str, problem: &str, limit: usize) -> Result<StateSpace, StateSpaceError> {
    let d = parse_domain(domain).unwrap();
    let p = parse_problem(problem, &d).unwrap();
    state_space(&d, &p, limit, &nsil_plan::Limit::none())
}

#[test]
fn hanoi_has_3_to_the_n_states_and_3_moves_each_but_three() {
    for n in 1..=5usize {
        let s = space(HANOI_DOMAIN, &hanoi_problem(n), 1_000).unwrap();
        let states = 3usize.pow(n as u32);
        assert_eq!(s.states.len(), states, "hanoi {n}");
        // Every state allows three moves except the three with one tower, which allow two.
        assert_eq!(s.transitions.len(), 3 * states - 3, "hanoi {n}");
        assert_eq!(s.goal_states.len(), 1);
        assert!(s
            .transitions
            .iter()
            .all(|t| t.action == "move" && t.args.len() == 3));
        assert!(s.transitions.iter().all(|t| t.from != t.to));
        // Every move can be undone: the graph is symmetric.
        for t in &s.transitions {
            assert!(s
                .transitions
                .iter()
                .any(|u| u.from == t.to && u.to == t.from));
        }
        assert!(s.statics.iter().any(|a| a.starts_with("(smaller")));
    }
}

#[test]
fn states_list_fluent_atoms_without_complements() {
    let domain = "(define (domain lamp) (:requirements :negative-preconditions)
      (:predicates (on) (broken ?x))
      (:action TURNON :parameters () :precondition (not (on)) :effect (on))
      (:action TURNOFF :parameters () :precondition (on) :effect (not (on)))
      (:action BREAK :parameters (?x) :precondition (and (on) (not (broken ?x)))
        :effect (broken ?x)))";
    let problem = "(define (problem p) (:domain lamp) (:objects a b) (:init)
      (:goal (and (broken a) (not (on)))))";
    let s = space(domain, problem, 100).unwrap();
    // on x broken(a) x broken(b)
    assert_eq!(s.states.len(), 8);
    assert_eq!(s.states[0], Vec::<String>::new());
    assert!(s
        .states
        .iter()
        .all(|st| st.iter().all(|a| !a.starts_with("(not-"))));
    let goals: Vec<&Vec<String>> = s.goal_states.iter().map(|&g| &s.states[g]).collect();
    assert_eq!(goals.len(), 2); // broken a, lamp off, b either way
    assert!(goals
        .iter()
        .all(|g| g.contains(&"(broken a)".to_owned()) && !g.contains(&"(on)".to_owned())));
}

#[test]
fn more_states_than_allowed_is_an_error() {
    let e = space(HANOI_DOMAIN, &hanoi_problem(4), 80).unwrap_err();
    assert_eq!(e, StateSpaceError::TooManyStates { limit: 80 });
    assert!(space(HANOI_DOMAIN, &hanoi_problem(4), 81).is_ok());
}

#[test]
fn unreachable_goal_marks_no_state() {
    let s = space(GRIPPER_DOMAIN, &gripper_problem(1), 1_000).unwrap();
    assert!(!s.goal_states.is_empty());
    let domain = "(define (domain d) (:requirements :negative-preconditions) (:predicates (p) (q))
      (:action a :parameters () :precondition (not (p)) :effect (p)))";
    let problem = "(define (problem x) (:domain d) (:init) (:goal (q)))";
    let s = space(domain, problem, 10).unwrap();
    assert_eq!(s.states.len(), 2);
    assert!(s.goal_states.is_empty());
}

#[test]
fn an_atom_added_and_deleted_stays_true_and_its_complement_false() {
    // With ?x = ?y, `step` adds and deletes (at ?x): the add wins. The negative
    // precondition on `at` makes the grounder keep a complement fact, which must follow
    // the add too; it once followed the delete, and the state then held both `(at a)` and
    // its complement, letting `leave` apply from a state where `(at a)` is true.
    let domain = "(define (domain d) (:requirements :negative-preconditions)
      (:predicates (at ?x) (done))
      (:action step :parameters (?x ?y) :precondition (at ?x)
        :effect (and (at ?y) (not (at ?x))))
      (:action leave :parameters (?x) :precondition (not (at ?x)) :effect (done)))";
    let problem = "(define (problem p) (:domain d) (:objects a) (:init (at a)) (:goal (done)))";
    let s = space(domain, problem, 100).unwrap();
    assert_eq!(s.states.len(), 1, "{:?}", s.states);
    assert_eq!(s.transitions.len(), 1); // step a a: a self-loop
    let d = parse_domain(domain).unwrap();
    let p = parse_problem(problem, &d).unwrap();
    assert!(matches!(
        nsil_plan::plan_parsed(&d, &p, &Default::default(), std::time::Instant::now()),
        Err(nsil_plan::PlanError::Unsolvable(_))
    ));
}
