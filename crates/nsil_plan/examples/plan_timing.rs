//! Plans generated benchmark tasks and prints time, length and work:
//! `cargo run --release -p nsil_plan --example plan_timing -- hanoi 3 12 [portfolio|ff|ehc|gbfs|bfs]`.

use std::time::Instant;

use nsil_plan::benchmarks::*;
use nsil_plan::{parse::parse_domain, parse::parse_problem, plan, validate, Options};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let family = args.first().map(String::as_str).unwrap_or("hanoi");
    let lo: usize = args.get(1).map_or(3, |a| a.parse().unwrap());
    let hi: usize = args.get(2).map_or(lo, |a| a.parse().unwrap());
    for n in lo..=hi {
        let (d, p) = match family {
            "hanoi" => (HANOI_DOMAIN.to_owned(), hanoi_problem(n)),
            "blocksworld" => (
                BLOCKSWORLD_DOMAIN.to_owned(),
                blocksworld_problem(
                    n,
                    std::env::var("SEED")
                        .ok()
                        .and_then(|s| s.parse().ok())
                        .unwrap_or(1),
                ),
            ),
            "gripper" => (GRIPPER_DOMAIN.to_owned(), gripper_problem(n)),
            other => panic!("unknown family {other}"),
        };
        let t = Instant::now();
        let search = match args.get(3).map(String::as_str) {
            Some("ehc") => nsil_plan::SearchMode::Ehc,
            Some("gbfs") => nsil_plan::SearchMode::Gbfs,
            Some("bfs") => nsil_plan::SearchMode::Bfs,
            Some("ff") => nsil_plan::SearchMode::Ff,
            _ => nsil_plan::SearchMode::Portfolio,
        };
        let options = Options {
            search,
            max_states: std::env::var("MAX_STATES")
                .ok()
                .and_then(|s| s.parse().ok()),
            ..Options::default()
        };
        match plan(&d, &p, &options) {
            Ok(pl) => {
                let secs = t.elapsed().as_secs_f64();
                let dom = parse_domain(&d).unwrap();
                let prob = parse_problem(&p, &dom).unwrap();
                let ok = validate(&dom, &prob, &pl.steps).is_ok();
                println!(
                    "{family} {n}: {:.3} s (ground {:.3}), length {}, {} , expanded {}, evaluated {}, facts {}, ops {}, valid {ok}",
                    secs, pl.ground_seconds, pl.steps.len(), pl.search, pl.stats.expanded, pl.stats.evaluated, pl.facts, pl.operators
                );
            }
            Err(e) => println!("{family} {n}: {e}"),
        }
    }
}
