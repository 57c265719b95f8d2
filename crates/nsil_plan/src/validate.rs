//! Plan validation on the lifted model: each step's action is instantiated from its schema
//! with the step's objects, its preconditions are checked in the current state, its effects
//! applied (deletes first, then adds), and the goal checked at the end. Independent of the
//! grounder and the search, so it can judge their output.

use std::collections::{HashMap, HashSet};

use crate::error::Pos;
use crate::pddl::{Atom, Domain, GroundAtom, Literal, Problem, Term};

/// One plan step: action name and object names (lowercased, as PDDL is case-insensitive).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Step {
    /// The action's name.
    pub action: String,
    /// The objects bound to its parameters.
    pub args: Vec<String>,
}

/// Why a plan is invalid: the failing step (0-based; `None` for the final goal check).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{}{reason}", step.map(|s| format!("step {} {}: ", s + 1, shown)).unwrap_or_else(|| "after the last step: ".into()))]
pub struct Invalid {
    /// Index of the failing step.
    pub step: Option<usize>,
    /// The step as written, e.g. `(move d1 d2 p3)`.
    pub shown: String,
    /// What is wrong.
    pub reason: String,
}

/// Checks `plan` for `problem`; on success returns the number of steps. Time linear in the
/// plan's size (names are looked up in hash tables).
pub fn validate(domain: &Domain, problem: &Problem, plan: &[Step]) -> Result<usize, Invalid> {
    let mut state: HashSet<GroundAtom> = problem.init.iter().cloned().collect();
    let actions: HashMap<&str, usize> = domain
        .actions
        .iter()
        .enumerate()
        .rev() // the first of two equal names wins, as a scan would find it
        .map(|(i, a)| (a.name.as_str(), i))
        .collect();
    let objects: HashMap<&str, u32> = problem
        .objects
        .iter()
        .enumerate()
        .rev()
        .map(|(i, o)| (o.0.as_str(), i as u32))
        .collect();
    let object = |name: &str| objects.get(name).copied();
    for (i, step) in plan.iter().enumerate() {
        let shown = format!(
            "({}{})",
            step.action,
            step.args
                .iter()
                .map(|a| format!(" {a}"))
                .collect::<String>()
        );
        let fail = |reason: String| Invalid {
            step: Some(i),
            shown: shown.clone(),
            reason,
        };
        let action = actions
            .get(step.action.as_str())
            .map(|&a| &domain.actions[a])
            .ok_or_else(|| fail(format!("unknown action {:?}", step.action)))?;
        if action.params.len() != step.args.len() {
            return Err(fail(format!(
                "action {:?} takes {} argument(s), given {}",
                action.name,
                action.params.len(),
                step.args.len()
            )));
        }
        let mut args = Vec::with_capacity(step.args.len());
        for (a, (pname, ptype)) in step.args.iter().zip(&action.params) {
            let o = object(a).ok_or_else(|| fail(format!("unknown object {a:?}")))?;
            let otype = problem.objects[o as usize].1;
            if !domain.is_subtype(otype, *ptype) {
                return Err(fail(format!(
                    "object {a:?} is a {}, but parameter {pname} needs a {}",
                    domain.types[otype].name, domain.types[*ptype].name
                )));
            }
            args.push(o);
        }
        let term = |t: &Term| -> u32 {
            match t {
                Term::Param(k) => args[*k],
                Term::Object(n) => object(n).expect("constants are objects"),
            }
        };
        let ground = |a: &Atom| GroundAtom {
            pred: a.pred,
            args: a.args.iter().map(term).collect(),
        };
        let name = |g: &GroundAtom| crate::ground::atom_name(domain, problem, g);
        for l in &action.pre {
            match l {
                Literal::Pos(a) => {
                    let g = ground(a);
                    if !state.contains(&g) {
                        return Err(fail(format!("precondition {} does not hold", name(&g))));
                    }
                }
                Literal::Neg(a) => {
                    let g = ground(a);
                    if state.contains(&g) {
                        return Err(fail(format!(
                            "precondition (not {}) does not hold",
                            name(&g)
                        )));
                    }
                }
                Literal::Eq(x, y) => {
                    if term(x) != term(y) {
                        return Err(fail("an equality precondition does not hold".into()));
                    }
                }
                Literal::Neq(x, y) => {
                    if term(x) == term(y) {
                        return Err(fail("an inequality precondition does not hold".into()));
                    }
                }
            }
        }
        let adds: Vec<GroundAtom> = action.add.iter().map(ground).collect();
        for d in &action.del {
            state.remove(&ground(d));
        }
        state.extend(adds);
    }
    let end = |reason: String| Invalid {
        step: None,
        shown: String::new(),
        reason,
    };
    if !problem.goal_satisfiable {
        return Err(end("the goal contains a false equality".into()));
    }
    for g in &problem.goal_pos {
        if !state.contains(g) {
            return Err(end(format!(
                "goal {} does not hold",
                crate::ground::atom_name(domain, problem, g)
            )));
        }
    }
    for g in &problem.goal_neg {
        if state.contains(g) {
            return Err(end(format!(
                "goal (not {}) does not hold",
                crate::ground::atom_name(domain, problem, g)
            )));
        }
    }
    Ok(plan.len())
}

/// A malformed plan text: where (1-based line and column, in characters) and why.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{}:{}: {reason}", pos.line, pos.column)]
pub struct PlanSyntaxError {
    /// Where.
    pub pos: Pos,
    /// Why, in plain words.
    pub reason: String,
}

/// Parses a plan in the IPC format: a sequence of steps `(action obj ...)`, usually one per
/// line, each optionally after a `N:` step number; `;` starts a comment that runs to the end
/// of the line. Every piece of text is read: anything else (text outside parentheses, an
/// empty `()`, a list inside a step, an unbalanced parenthesis) is an error saying where.
/// Names are lowercased, as PDDL is case-insensitive.
pub fn parse_plan(text: &str) -> Result<Vec<Step>, PlanSyntaxError> {
    let err = |pos: Pos, reason: String| PlanSyntaxError { pos, reason };
    let mut steps = Vec::new();
    let mut chars = text.chars().peekable();
    let mut here = Pos { line: 1, column: 1 };
    // The step being read: where its '(' is and its words so far.
    let mut open: Option<(Pos, Vec<String>)> = None;
    let mut word = String::new();
    let mut word_at = here;
    // Ends the word being read, if any: into the step, or (outside one) as a step number.
    let end_word = |word: &mut String, at: Pos, open: &mut Option<(Pos, Vec<String>)>| {
        if word.is_empty() {
            return Ok(());
        }
        let w = std::mem::take(word);
        match open {
            Some((_, words)) => {
                words.push(w.to_lowercase());
                Ok(())
            }
            None if w
                .strip_suffix(':')
                .is_some_and(|n| n.parse::<f64>().is_ok()) =>
            {
                Ok(())
            }
            None => Err(err(
                at,
                format!("expected a step like (move a b), found {w:?}"),
            )),
        }
    };
    while let Some(c) = chars.next() {
        let at = here;
        if c == '\n' {
            here = Pos {
                line: here.line + 1,
                column: 1,
            };
        } else {
            here.column += 1;
        }
        match c {
            ';' => {
                end_word(&mut word, word_at, &mut open)?;
                while chars.next_if(|&d| d != '\n').is_some() {
                    here.column += 1;
                }
            }
            '(' => {
                end_word(&mut word, word_at, &mut open)?;
                if open.is_some() {
                    return Err(err(
                        at,
                        "a list inside a step: a step is (action obj ...)".into(),
                    ));
                }
                open = Some((at, Vec::new()));
            }
            ')' => {
                end_word(&mut word, word_at, &mut open)?;
                let Some((start, words)) = open.take() else {
                    return Err(err(at, "unbalanced parenthesis: unexpected ')'".into()));
                };
                let mut words = words.into_iter();
                let Some(action) = words.next() else {
                    return Err(err(start, "empty step ()".into()));
                };
                steps.push(Step {
                    action,
                    args: words.collect(),
                });
            }
            c if c.is_whitespace() => end_word(&mut word, word_at, &mut open)?,
            c => {
                if word.is_empty() {
                    word_at = at;
                }
                word.push(c);
            }
        }
    }
    end_word(&mut word, word_at, &mut open)?;
    if let Some((start, _)) = open {
        return Err(err(
            start,
            "unbalanced parenthesis: this '(' is never closed".into(),
        ));
    }
    Ok(steps)
}
