//! The planner's front door: parse, ground, search. The default strategy is FF's, in four
//! stages, each run only if the one before got stuck: enforced hill-climbing along FF's goal
//! agenda ([`crate::agenda`], where the goals have an order); enforced hill-climbing with
//! helpful actions and added-goal deletion on the whole goal; the same without added-goal
//! deletion; complete greedy best-first search.
//!
//! Why the agenda: blocksworld's towers must be built bottom up, and hill-climbing on the
//! whole goal wanders on plateaus (40 blocks: 85,000 to 825,000 evaluations and 5-53 s over
//! four seeds); stage by stage it needs a few hundred (0.2 s). On Hanoi it gets stuck at
//! once (a few dozen evaluations) and the stages after it find the plan as before.
//!
//! Why two hill-climbing stages: added-goal deletion is what carries FF through tasks with
//! goals that must be built in order (blocksworld: without it a 20-block task sat on one
//! plateau for over a minute; with it, 0.05 s), but on Towers of Hanoi every useful move
//! temporarily undoes a goal, so it prunes everything and hill-climbing gets stuck in its
//! first breadth-first search, after a few dozen evaluations. Plain hill-climbing then solves
//! Hanoi with optimal plans. Trying the pruned search first costs Hanoi nothing measurable.
//!
//! [`SearchMode::Optimal`] is A* with LM-cut instead: shortest plans, for tasks small enough
//! to afford them (every extra step of a plan a robot executes is another chance to fail).
//!
//! The default, [`SearchMode::Portfolio`], races FF's stages against blind breadth-first
//! search on two threads ([`crate::portfolio`]): the one done with less work wins, by a
//! rule that does not depend on timing, so the same task always gets the same plan.

use std::time::{Duration, Instant};

use crate::agenda;
use crate::error::PddlError;
use crate::ground::{ground, GroundError};
use crate::limit::Limit;
use crate::parse::{parse_domain_within, parse_problem_within, ParseError};
use crate::pddl::{Domain, Problem};
use crate::portfolio;
use crate::search::bfs::{self, Stopped};
use crate::search::{astar, ehc, gbfs, Engine, HeuristicKind, Outcome, Stats};
use crate::task::Task;
use crate::validate::Step;

/// Which search to run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SearchMode {
    /// FF: enforced hill-climbing along the goal agenda ([`crate::agenda`]; where the goals
    /// have an order), then on the whole goal (with, then without added-goal deletion), and
    /// greedy best-first search from scratch if both fail.
    Ff,
    /// Enforced hill-climbing on the whole goal only, both variants (incomplete; no agenda).
    Ehc,
    /// Greedy best-first search only.
    Gbfs,
    /// A* with an admissible heuristic (LM-cut unless told otherwise): a shortest plan, at
    /// a cost that grows much faster with the task than the other modes'.
    Optimal,
    /// Blind breadth-first search: a shortest plan, fast where the reachable state space
    /// is small (it may hold all of it; at most [`Options::max_states`] states).
    Bfs,
    /// [`SearchMode::Ff`] and [`SearchMode::Bfs`] raced on two threads; the one that needs
    /// less work wins ([`crate::portfolio`]). The default.
    Portfolio,
}

impl SearchMode {
    /// The heuristic the mode uses when [`Options::heuristic`] names none.
    pub fn default_heuristic(self) -> HeuristicKind {
        match self {
            SearchMode::Optimal => HeuristicKind::LmCut,
            _ => HeuristicKind::Ff,
        }
    }
}

/// Planner settings.
#[derive(Clone, Copy, Debug)]
pub struct Options {
    /// The search strategy.
    pub search: SearchMode,
    /// The heuristic; `None` picks the search's own ([`SearchMode::default_heuristic`]).
    /// Optimal search takes only admissible ones.
    pub heuristic: Option<HeuristicKind>,
    /// Wall-clock limit for the whole call: parsing (for [`plan`]), grounding and search.
    /// One too large to represent is no limit.
    pub timeout: Option<Duration>,
    /// The most states breadth-first search keeps ([`SearchMode::Bfs`], and the portfolio's
    /// member, which gives up there and leaves the race to FF's); `None`: as many as fit in
    /// [`BFS_MEMORY`] bytes.
    pub max_states: Option<usize>,
}

/// The memory breadth-first search may fill with states by default (4 GiB; Hanoi 16,
/// all 43 million states, takes about 2).
pub const BFS_MEMORY: usize = 4 << 30;

impl Options {
    /// The most states breadth-first search keeps on `task`.
    pub fn states_for(&self, task: &Task) -> usize {
        // Per state: its words, its parent link (8), about 13 bytes of table.
        self.max_states
            .unwrap_or(BFS_MEMORY / (task.words() * 8 + 21))
    }
}

impl Default for Options {
    fn default() -> Self {
        Options {
            search: SearchMode::Portfolio,
            heuristic: None,
            timeout: None,
            max_states: None,
        }
    }
}

/// A plan and how it was found.
#[derive(Clone, Debug)]
pub struct Plan {
    /// The steps in order.
    pub steps: Vec<Step>,
    /// Which search found it: `"agenda"` (hill-climbing along the goal agenda),
    /// `"ehc+agd"` (hill-climbing with added-goal deletion),
    /// `"ehc"` (plain hill-climbing), `"gbfs"`, `"astar"` (optimal) or `"bfs"` (blind
    /// breadth-first, shortest).
    pub search: &'static str,
    /// Work done by all searches run (a failed EHC included); for the portfolio, the
    /// winner's (the loser's depends on when it was stopped).
    pub stats: Stats,
    /// Ground facts and operators of the task.
    pub facts: usize,
    /// Ground operators.
    pub operators: usize,
    /// Seconds spent parsing and grounding.
    pub ground_seconds: f64,
    /// Seconds spent searching.
    pub search_seconds: f64,
}

/// Why no plan was returned.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PlanError {
    /// The input is not valid PDDL (or uses unsupported features).
    #[error(transparent)]
    Pddl(#[from] PddlError),
    /// The task has no solution; the reason says how this is known.
    #[error("unsolvable: {0}")]
    Unsolvable(String),
    /// The time limit passed.
    #[error("no plan within the time limit of {seconds:.3} s ({stage})")]
    Timeout {
        /// The limit.
        seconds: f64,
        /// What was running: parsing, grounding or search.
        stage: &'static str,
        /// Work done before the limit.
        stats: Stats,
    },
    /// An incomplete search (EHC alone) failed; the task may still be solvable.
    #[error("{0}")]
    Incomplete(String),
    /// The options do not go together (an inadmissible heuristic for optimal search).
    #[error("{0}")]
    Options(String),
}

/// Plans from PDDL text; `options.timeout` counts from the call, parsing included.
pub fn plan(domain: &str, problem: &str, options: &Options) -> Result<Plan, PlanError> {
    plan_within(
        domain,
        problem,
        options,
        &Limit::after(Instant::now(), options.timeout),
    )
}

/// Plans from PDDL text within `limit` (a deadline and/or a cancel flag), which bounds the
/// whole call, parsing included, in place of `options.timeout`.
pub fn plan_within(
    domain: &str,
    problem: &str,
    options: &Options,
    limit: &Limit,
) -> Result<Plan, PlanError> {
    let start = Instant::now();
    let parsing = |e: ParseError| match e {
        ParseError::Pddl(e) => PlanError::Pddl(e),
        ParseError::Expired => PlanError::Timeout {
            seconds: limit.seconds(),
            stage: "parsing",
            stats: Stats::default(),
        },
    };
    let d = parse_domain_within(domain, limit).map_err(parsing)?;
    let p = parse_problem_within(problem, &d, limit).map_err(parsing)?;
    if limit.expired() {
        return Err(parsing(ParseError::Expired));
    }
    plan_parsed_within(&d, &p, options, limit, start)
}

/// Plans for an already parsed task; `start` is when the caller's clock started.
pub fn plan_parsed(
    domain: &Domain,
    problem: &Problem,
    options: &Options,
    start: Instant,
) -> Result<Plan, PlanError> {
    let limit = Limit::after(start, options.timeout);
    plan_parsed_within(domain, problem, options, &limit, start)
}

/// Plans for an already parsed task within `limit` (in place of `options.timeout`);
/// `start` is when the caller's clock started (it counts towards `ground_seconds`).
pub fn plan_parsed_within(
    domain: &Domain,
    problem: &Problem,
    options: &Options,
    limit: &Limit,
    start: Instant,
) -> Result<Plan, PlanError> {
    let heuristic = options
        .heuristic
        .unwrap_or(options.search.default_heuristic());
    if options.search == SearchMode::Optimal && !heuristic.admissible() {
        return Err(PlanError::Options(format!(
            "optimal search needs an admissible heuristic (LM-cut or h_max), not {heuristic:?}"
        )));
    }
    let grounding_timeout = || PlanError::Timeout {
        seconds: limit.seconds(),
        stage: "grounding",
        stats: Stats::default(),
    };
    let task = ground(domain, problem, limit).map_err(|e| match e {
        GroundError::Unsolvable(r) => PlanError::Unsolvable(r),
        GroundError::Timeout => grounding_timeout(),
    })?;
    let ground_seconds = start.elapsed().as_secs_f64();
    let t_search = Instant::now();
    let (concluded, stats) = match options.search {
        SearchMode::Portfolio => {
            portfolio::race(&task, heuristic, limit, options.states_for(&task))
                .map_err(|e| e.into_error(limit))?
        }
        SearchMode::Bfs => {
            let mut stats = Stats::default();
            let outcome = bfs::search(&task, limit, options.states_for(&task), &mut stats, None);
            let timeout = |stats| PlanError::Timeout {
                seconds: limit.seconds(),
                stage: "search",
                stats,
            };
            match outcome {
                Ok(o) => (Concluded::of(o, "bfs"), stats),
                Err(Stopped::Timeout(_)) => return Err(timeout(stats)),
                Err(Stopped::Full { states }) => {
                    return Err(PlanError::Incomplete(bfs::gave_up(states)))
                }
            }
        }
        mode => {
            let mut engine =
                Engine::new(&task, heuristic, limit).map_err(|_| grounding_timeout())?;
            let concluded = heuristic_search(&mut engine, mode).map_err(|e| match e {
                Failure::Timeout => PlanError::Timeout {
                    seconds: limit.seconds(),
                    stage: "search",
                    stats: engine.stats,
                },
                Failure::Incomplete(why) => PlanError::Incomplete(why),
            })?;
            (concluded, engine.stats)
        }
    };
    let (ops, which) = match concluded {
        Concluded::Plan(ops, which) => (ops, which),
        Concluded::Unsolvable(why) => return Err(PlanError::Unsolvable(why)),
    };
    Ok(Plan {
        steps: ops
            .iter()
            .map(|&o| step(domain, problem, &task, o))
            .collect(),
        search: which,
        stats,
        facts: task.facts.len(),
        operators: task.ops.len(),
        ground_seconds,
        search_seconds: t_search.elapsed().as_secs_f64(),
    })
}

/// What a complete search concluded: a plan (and which search found it) or that there is
/// none (and how that is known).
pub(crate) enum Concluded {
    Plan(Vec<u32>, &'static str),
    Unsolvable(String),
}

impl Concluded {
    /// A complete search's outcome, named `which` if it is a plan.
    pub(crate) fn of(outcome: Outcome, which: &'static str) -> Self {
        match outcome {
            Outcome::Plan(p) => Concluded::Plan(p, which),
            Outcome::DeadEnd => Concluded::Unsolvable(
                "the goal is unreachable from the initial state even ignoring deletes".into(),
            ),
            Outcome::Exhausted { states } => Concluded::Unsolvable(format!(
                "complete search exhausted all {states} reachable states without reaching the goal"
            )),
        }
    }
}

/// Why a heuristic search ended without concluding.
pub(crate) enum Failure {
    Timeout,
    Incomplete(String),
}

/// The heuristic modes ([`SearchMode::Ff`], [`SearchMode::Ehc`], [`SearchMode::Gbfs`],
/// [`SearchMode::Optimal`]) on a prepared engine (the portfolio runs the first).
pub(crate) fn heuristic_search(
    engine: &mut Engine,
    mode: SearchMode,
) -> Result<Concluded, Failure> {
    let timeout = |_| Failure::Timeout;
    if matches!(mode, SearchMode::Ff | SearchMode::Ehc) {
        if engine.is_goal(&engine.initial()) {
            return Ok(Concluded::Plan(Vec::new(), "ehc"));
        }
        // FF's goal agenda first (not for `Ehc`, which is hill-climbing on the whole goal).
        let stages = match mode {
            SearchMode::Ff => agenda::stages(engine.task, engine.limit()).map_err(timeout)?,
            _ => Vec::new(),
        };
        if stages.len() > 1 {
            if let Some(p) = agenda::search(engine, &stages).map_err(timeout)? {
                return Ok(Concluded::Plan(p, "agenda"));
            }
        }
        if let Some(p) = ehc::search(engine, true).map_err(timeout)? {
            return Ok(Concluded::Plan(p, "ehc+agd"));
        }
        if let Some(p) = ehc::search(engine, false).map_err(timeout)? {
            return Ok(Concluded::Plan(p, "ehc"));
        }
        if mode == SearchMode::Ehc {
            return Err(Failure::Incomplete(
                "enforced hill-climbing got stuck (it is incomplete); search \"ff\" falls back to complete best-first search".into(),
            ));
        }
    }
    if mode == SearchMode::Optimal {
        Ok(Concluded::of(
            astar::search(engine).map_err(timeout)?,
            "astar",
        ))
    } else {
        Ok(Concluded::of(
            gbfs::search(engine).map_err(timeout)?,
            "gbfs",
        ))
    }
}

/// Operator `o` of `task` as a plan step (schema name and object names).
pub(crate) fn step(domain: &Domain, problem: &Problem, task: &Task, o: u32) -> Step {
    let op = &task.ops[o as usize];
    Step {
        action: domain.actions[op.action].name.clone(),
        args: op
            .args
            .iter()
            .map(|&a| problem.objects[a as usize].0.clone())
            .collect(),
    }
}
