//! # nsil_plan
//!
//! A classical planner for the STRIPS fragment nsil's learned domains use (and the classical
//! benchmarks): `:strips`, `:typing`, `:negative-preconditions`, `:equality`, constants and
//! 0-ary predicates.
//!
//! - [`parse`]: PDDL text to the lifted model ([`pddl`]), errors with line and column.
//! - [`ground`]: reachability-based grounding into a [`task::Task`], statics compiled away.
//! - [`heuristic`]: h_FF with helpful actions, h_add; admissible h_max and LM-cut.
//! - [`search`]: enforced hill-climbing, greedy best-first search and A* over packed states.
//! - [`agenda`]: FF's goal agenda (goals in stages, by orderings found with [`mutex`]es).
//! - [`validate`]: an independent plan checker on the lifted model.
//! - [`planner`]: all of it behind [`plan`].
//! - [`limit`]: the deadline and cancel flag every stage asks as it goes.
//!
//! ```
//! let domain = "(define (domain switch) (:predicates (on))
//!   (:action flip :parameters () :precondition (not (on)) :effect (on)))";
//! let problem = "(define (problem p) (:domain switch) (:init) (:goal (on)))";
//! let plan = nsil_plan::plan(domain, problem, &Default::default()).unwrap();
//! assert_eq!(plan.steps.len(), 1);
//! assert_eq!(plan.steps[0].action, "flip");
//! ```
#![warn(missing_docs)]

pub mod agenda;
pub mod benchmarks;
pub mod error;
pub mod ground;
pub mod heuristic;
pub mod limit;
pub mod mutex;
pub mod parse;
pub mod pddl;
pub mod planner;
pub mod portfolio;
pub mod search;
pub mod state;
pub mod state_space;
pub mod task;
mod tuples;
pub mod validate;

pub use error::{PddlError, Pos, Source};
pub use limit::Limit;
pub use planner::{
    plan, plan_parsed, plan_parsed_within, plan_within, Options, Plan, PlanError, SearchMode,
};
pub use search::{HeuristicKind, Stats};
pub use state_space::{state_space, StateSpace, StateSpaceError, Transition};
pub use validate::{parse_plan, validate, Invalid, PlanSyntaxError, Step};
