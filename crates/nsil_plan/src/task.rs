//! The grounded planning task the search works on: numbered facts, operators as lists of fact
//! ids, the initial state and the goal.

/// Index of a ground fact.
pub type FactId = u32;

/// A ground operator.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Op {
    /// The action schema (index into the domain's actions).
    pub action: usize,
    /// The objects bound to the schema's parameters (indices into the problem's objects).
    pub args: Vec<u32>,
    /// Facts that must hold (sorted, distinct).
    pub pre: Vec<FactId>,
    /// Facts made true (sorted, distinct).
    pub add: Vec<FactId>,
    /// Facts made false (sorted, distinct, disjoint from `add`).
    pub del: Vec<FactId>,
}

/// A grounded STRIPS task. Negative preconditions and goals have been compiled into
/// complement facts (`(not-p a)`), so every condition is a positive fact.
#[derive(Clone, Debug)]
pub struct Task {
    /// Fact names, e.g. `(on d1 d2)`.
    pub facts: Vec<String>,
    /// Whether each fact is a complement `(not-p ...)` made up for a negative condition
    /// rather than an atom of the problem.
    pub complement: Vec<bool>,
    /// Operators.
    pub ops: Vec<Op>,
    /// Op names, e.g. `(move d1 d2 peg3)`, by op index.
    pub op_names: Vec<String>,
    /// Facts true in the initial state (sorted).
    pub init: Vec<FactId>,
    /// Facts that must hold at the end (sorted).
    pub goal: Vec<FactId>,
}

impl Task {
    /// Number of 64-bit words a state of this task takes.
    pub fn words(&self) -> usize {
        self.facts.len().div_ceil(64).max(1)
    }
}
