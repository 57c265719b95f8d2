//! The goal agenda's parts: h^2 mutexes are sound (no reachable state holds an exclusive
//! pair) and find the pairs the agenda relies on; goals come in the order towers are built.

use std::collections::{HashSet, VecDeque};

use nsil_plan::agenda::stages;
use nsil_plan::benchmarks::*;
use nsil_plan::ground::ground;
use nsil_plan::mutex::Mutexes;
use nsil_plan::parse::{parse_domain, parse_problem};
use nsil_plan::search::successors::apply;
use nsil_plan::state;
use nsil_plan::task::Task;
use nsil_plan::Limit;

fn task(domain: &str, problem: &str) -> Task {
    let d = parse_domain(domain).unwrap();
    let p = parse_problem(problem, &d).unwrap();
    ground(&d, &p, &Limit::none()).unwrap_or_else(|_| panic!("grounds"))
}

fn fact(t: &Task, name: &str) -> u32 {
    t.facts
        .iter()
        .position(|f| f == name)
        .unwrap_or_else(|| panic!("{name}")) as u32
}

/// Every state reachable from the initial one (breadth-first over the ground operators).
fn reachable(t: &Task) -> Vec<Vec<u64>> {
    let start = state::from_facts(t.words(), &t.init);
    let mut seen = HashSet::from([start.clone()]);
    let mut queue = VecDeque::from([start]);
    let mut out = Vec::new();
    let mut next = Vec::new();
    while let Some(s) = queue.pop_front() {
        for (o, op) in t.ops.iter().enumerate() {
            if op.pre.iter().all(|&p| state::has(&s, p)) {
                apply(t, &s, o as u32, &mut next);
                if seen.insert(next.clone()) {
                    queue.push_back(next.clone());
                }
            }
        }
        out.push(s);
    }
    out
}

#[test]
fn no_reachable_state_holds_a_mutex_pair() {
    for (domain, problem) in [
        (BLOCKSWORLD_DOMAIN, blocksworld_problem(4, 0)),
        (BLOCKSWORLD_DOMAIN, blocksworld_problem(5, 3)),
        (HANOI_DOMAIN, hanoi_problem(3)),
        (GRIPPER_DOMAIN, gripper_problem(3)),
    ] {
        let t = task(domain, &problem);
        let m = Mutexes::of(&t, &Limit::none()).unwrap();
        let states = reachable(&t);
        let mut exclusive = 0;
        for p in 0..t.facts.len() as u32 {
            for q in 0..t.facts.len() as u32 {
                exclusive += usize::from(m.exclusive(p, q));
            }
        }
        assert!(exclusive > 0);
        for s in &states {
            let on: Vec<u32> = (0..t.facts.len() as u32)
                .filter(|&f| state::has(s, f))
                .collect();
            for &p in &on {
                assert!(m.reachable(p), "{}", t.facts[p as usize]);
                for &q in &on {
                    assert!(
                        !m.exclusive(p, q),
                        "{} and {} hold together",
                        t.facts[p as usize],
                        t.facts[q as usize]
                    );
                }
            }
        }
    }
}

#[test]
fn mutexes_say_a_block_has_one_place_and_the_hand_one_block() {
    let t = task(BLOCKSWORLD_DOMAIN, &blocksworld_problem(4, 1));
    let m = Mutexes::of(&t, &Limit::none()).unwrap();
    let f = |n: &str| fact(&t, n);
    assert!(m.exclusive(f("(on b1 b2)"), f("(on b3 b2)")));
    assert!(m.exclusive(f("(on b1 b2)"), f("(on b1 b3)")));
    assert!(m.exclusive(f("(on b1 b2)"), f("(clear b2)")));
    assert!(m.exclusive(f("(holding b1)"), f("(holding b2)")));
    assert!(m.exclusive(f("(holding b1)"), f("(arm-empty)")));
    assert!(!m.exclusive(f("(on b1 b2)"), f("(on b2 b3)")));
    assert!(!m.exclusive(f("(holding b1)"), f("(clear b2)")));
}

fn names(t: &Task, stages: &[Vec<u32>]) -> Vec<Vec<String>> {
    stages
        .iter()
        .map(|s| s.iter().map(|&f| t.facts[f as usize].clone()).collect())
        .collect()
}

#[test]
fn towers_are_built_bottom_up() {
    let tower = "(define (problem tower) (:domain blocksworld) (:objects b1 b2 b3 b4)
      (:init (arm-empty) (on-table b1) (on-table b2) (on-table b3) (on-table b4)
             (clear b1) (clear b2) (clear b3) (clear b4))
      (:goal (and (on b1 b2) (on b2 b3) (on b3 b4) (on-table b4))))";
    let t = task(BLOCKSWORLD_DOMAIN, tower);
    assert_eq!(
        names(&t, &stages(&t, &Limit::none()).ok().unwrap()),
        [
            vec!["(on-table b4)"],
            vec!["(on b3 b4)"],
            vec!["(on b2 b3)"],
            vec!["(on b1 b2)"]
        ]
    );
    // Hanoi's tower likewise; independent goals share a stage (two towers of two).
    let t = task(HANOI_DOMAIN, &hanoi_problem(3));
    let got = names(&t, &stages(&t, &Limit::none()).ok().unwrap());
    assert_eq!(got.len(), 3, "{got:?}");
    assert!(got[0][0].starts_with("(on d3"), "{got:?}");
    let two = "(define (problem two) (:domain blocksworld) (:objects b1 b2 b3 b4)
      (:init (arm-empty) (on-table b1) (on-table b2) (on-table b3) (on-table b4)
             (clear b1) (clear b2) (clear b3) (clear b4))
      (:goal (and (on b1 b2) (on b3 b4))))";
    let t = task(BLOCKSWORLD_DOMAIN, two);
    assert_eq!(
        names(&t, &stages(&t, &Limit::none()).ok().unwrap()),
        [vec!["(on b1 b2)", "(on b3 b4)"]]
    );
}
