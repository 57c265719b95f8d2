//! Planner scaling (`cargo bench`): Towers of Hanoi with 3 pegs from 3 discs up to the
//! largest solved within the limit, with the default search (the portfolio) and with FF's
//! alone; then blocksworld (4 operators, seeded random instances; at 40 blocks ten seeds
//! and their median) and gripper; then optimal search (A* with LM-cut) on the same
//! families, up to where it stops within the limit. One run per task (they take seconds to minutes, so repeated sampling would
//! only measure patience); every plan is validated. Set `NSIL_BENCH_LIMIT` (seconds, default
//! 60) and `NSIL_BENCH_HANOI_MAX` (default 20) to change the bounds.

use std::time::{Duration, Instant};

use nsil_plan::benchmarks::*;
use nsil_plan::parse::{parse_domain, parse_problem};
use nsil_plan::{plan_parsed, validate, Options, PlanError, SearchMode};

fn env(name: &str, default: u64) -> u64 {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// Plans one task; prints a row and returns its seconds if it was solved.
fn row(
    name: &str,
    domain: &str,
    problem: &str,
    (limit, search): (Duration, SearchMode),
    optimal: Option<usize>,
) -> Option<f64> {
    let d = parse_domain(domain).expect("generated domains parse");
    let p = parse_problem(problem, &d).expect("generated problems parse");
    let options = Options {
        search,
        timeout: Some(limit),
        ..Options::default()
    };
    let t = Instant::now();
    match plan_parsed(&d, &p, &options, t) {
        Ok(plan) => {
            let secs = t.elapsed().as_secs_f64();
            let valid = validate(&d, &p, &plan.steps).is_ok();
            println!(
                "{name:<16} {secs:>9.3} {:>8} {:>9} {:>7} {:>11} {:>11} {:>7} {:>6}",
                plan.steps.len(),
                optimal.map_or("-".to_owned(), |o| o.to_string()),
                plan.search,
                plan.stats.expanded,
                plan.stats.evaluated,
                plan.operators,
                if valid { "yes" } else { "NO" }
            );
            assert!(valid, "{name}: the planner returned an invalid plan");
            Some(secs)
        }
        Err(PlanError::Timeout { .. }) => {
            println!("{name:<16} {:>9}", format!(">{}s", limit.as_secs()));
            None
        }
        Err(e) => panic!("{name}: {e}"),
    }
}

fn main() {
    // `cargo test --benches` runs bench targets with `--bench` absent: stay quick then.
    let quick = !std::env::args().any(|a| a == "--bench");
    let limit = Duration::from_secs(env("NSIL_BENCH_LIMIT", if quick { 5 } else { 60 }));
    let hanoi_max = env("NSIL_BENCH_HANOI_MAX", if quick { 8 } else { 20 }) as usize;
    println!(
        "{:<16} {:>9} {:>8} {:>9} {:>7} {:>11} {:>11} {:>7} {:>6}",
        "task", "seconds", "length", "optimal", "by", "expanded", "evaluated", "ops", "valid"
    );
    let default = (limit, SearchMode::Portfolio);
    for (search, mark) in [(default, ""), ((limit, SearchMode::Ff), " ff")] {
        for n in 3..=hanoi_max {
            let (name, p) = (format!("hanoi-{n}{mark}"), hanoi_problem(n));
            if row(&name, HANOI_DOMAIN, &p, search, Some((1 << n) - 1)).is_none() {
                break;
            }
        }
    }
    for n in [10, 20, 30, 40] {
        if quick && n > 10 {
            break;
        }
        let p = blocksworld_problem(n, 1);
        row(
            &format!("blocksworld-{n}"),
            BLOCKSWORLD_DOMAIN,
            &p,
            default,
            None,
        );
    }
    if !quick {
        let mut times: Vec<f64> = (0..10)
            .map(|seed| {
                let p = blocksworld_problem(40, seed);
                let name = format!("blocksworld-40/{seed}");
                row(&name, BLOCKSWORLD_DOMAIN, &p, default, None).unwrap_or(f64::INFINITY)
            })
            .collect();
        times.sort_by(f64::total_cmp);
        println!(
            "blocksworld-40: median of 10 seeds {:.3} s, slowest {:.3} s",
            (times[4] + times[5]) / 2.0,
            times[9]
        );
    }
    for n in [10, 20, 50, 100] {
        let optimal = Some(3 * n - usize::from(n % 2 == 0));
        row(
            &format!("gripper-{n}"),
            GRIPPER_DOMAIN,
            &gripper_problem(n),
            default,
            optimal,
        );
    }
    // Optimal search: each family until the first task over the limit.
    let astar = (limit, SearchMode::Optimal);
    for n in 3..=hanoi_max {
        let (name, p) = (format!("hanoi-{n}*"), hanoi_problem(n));
        if row(&name, HANOI_DOMAIN, &p, astar, Some((1 << n) - 1)).is_none() {
            break;
        }
    }
    for n in (6..=if quick { 8 } else { 20 }).step_by(2) {
        let (name, p) = (format!("blocksworld-{n}*"), blocksworld_problem(n, 1));
        if row(&name, BLOCKSWORLD_DOMAIN, &p, astar, None).is_none() {
            break;
        }
    }
    for n in [2, 4, 6, 8, 10, 12] {
        let optimal = Some(3 * n - usize::from(n % 2 == 0));
        if row(
            &format!("gripper-{n}*"),
            GRIPPER_DOMAIN,
            &gripper_problem(n),
            astar,
            optimal,
        )
        .is_none()
        {
            break;
        }
    }
}
