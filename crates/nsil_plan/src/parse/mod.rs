//! PDDL parsing: text to [`Domain`] and [`Problem`], with positioned errors.
//!
//! Supported: `:strips`, `:typing` (type hierarchies), `:negative-preconditions`,
//! `:equality`, constants, 0-ary predicates, `and`/`not` in preconditions and goals, comments,
//! any letter case. Other constructs (`or`, quantifiers, conditional effects, numeric fluents,
//! costs, durative actions, derived predicates) are reported as unsupported where they appear.
//!
//! Parsing takes time linear in the input: names are looked up in hash tables, never by
//! scanning declarations, so a domain with 100,000 predicates or types parses as fast as its
//! size allows (the planner's time limit starts before parsing and is checked after it).

mod lexer;
pub mod sexpr;

use std::collections::{HashMap, HashSet};

use sexpr::SExpr;

use crate::error::{PddlError, Pos, Source};
use crate::limit::Limit;
use crate::pddl::{
    Action, Atom, Domain, GroundAtom, Literal, Predicate, Problem, Term, Type, TypeId,
};

/// Requirements whose features nsil_plan implements.
const SUPPORTED: &[&str] = &[":strips", ":typing", ":negative-preconditions", ":equality"];

/// Requirements that may be declared (many domains declare more than they use); their
/// features are rejected where they are used.
const TOLERATED: &[&str] = &[
    ":adl",
    ":disjunctive-preconditions",
    ":existential-preconditions",
    ":universal-preconditions",
    ":quantified-preconditions",
    ":conditional-effects",
    ":action-costs",
];

/// Requirements rejected outright.
const UNSUPPORTED: &[&str] = &[
    ":numeric-fluents",
    ":fluents",
    ":object-fluents",
    ":durative-actions",
    ":duration-inequalities",
    ":continuous-effects",
    ":derived-predicates",
    ":timed-initial-literals",
    ":preferences",
    ":constraints",
];

/// Connectives and constructs outside the supported fragment, with what to say about them.
fn unsupported_construct(head: &str) -> Option<&'static str> {
    Some(match head {
        "or" => "disjunction ('or') is not supported: preconditions and goals are conjunctions of literals",
        "imply" => "'imply' is not supported: preconditions and goals are conjunctions of literals",
        "exists" | "forall" => "quantifiers are not supported: preconditions and goals are conjunctions of literals",
        "when" => "conditional effects ('when') are not supported",
        "increase" | "decrease" | "assign" | "scale-up" | "scale-down" => {
            "numeric effects (action costs, fluents) are not supported"
        }
        _ => return None,
    })
}

/// Why parsing within a [`Limit`] gave nothing.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum ParseError {
    /// The input is not valid PDDL (or uses unsupported features).
    #[error(transparent)]
    Pddl(#[from] PddlError),
    /// The limit expired first.
    #[error("the limit expired while parsing")]
    Expired,
}

/// The PDDL error of a parse that had no limit.
fn unlimited<T>(r: Result<T, ParseError>) -> Result<T, PddlError> {
    r.map_err(|e| match e {
        ParseError::Pddl(e) => e,
        ParseError::Expired => unreachable!("no limit"),
    })
}

struct Ctx {
    source: Source,
}

/// Declared names, for lookups in constant time.
#[derive(Default)]
struct Names {
    types: HashMap<String, TypeId>,
    predicates: HashMap<String, usize>,
    constants: HashSet<String>,
}

impl Names {
    /// The names of a parsed domain.
    fn of(d: &Domain) -> Self {
        Names {
            types: type_index(d),
            predicates: d
                .predicates
                .iter()
                .enumerate()
                .map(|(i, p)| (p.name.clone(), i))
                .collect(),
            constants: d.constants.iter().map(|c| c.0.clone()).collect(),
        }
    }
}

fn type_index(d: &Domain) -> HashMap<String, TypeId> {
    d.types
        .iter()
        .enumerate()
        .map(|(i, t)| (t.name.clone(), i))
        .collect()
}

impl Ctx {
    fn err(&self, pos: Pos, reason: impl Into<String>) -> PddlError {
        PddlError::new(self.source, pos, reason)
    }

    fn list<'a>(&self, e: &'a SExpr, what: &str) -> Result<&'a [SExpr], PddlError> {
        e.list()
            .ok_or_else(|| self.err(e.pos(), format!("expected {what}, found {}", e.describe())))
    }

    fn atom<'a>(&self, e: &'a SExpr, what: &str) -> Result<&'a str, PddlError> {
        e.atom()
            .ok_or_else(|| self.err(e.pos(), format!("expected {what}, found {}", e.describe())))
    }

    /// A `(:keyword ...)` section: its keyword and the items after it.
    fn section<'a>(
        &self,
        sec: &'a SExpr,
        example: &str,
    ) -> Result<(&'a str, &'a [SExpr]), PddlError> {
        let items = self.list(sec, example)?;
        let head = items
            .first()
            .and_then(SExpr::atom)
            .ok_or_else(|| self.err(sec.pos(), format!("expected {example}")))?;
        Ok((head, &items[1..]))
    }

    /// Records a section keyword; a second section with it is an error.
    fn once(&self, seen: &mut HashMap<String, Pos>, head: &str, pos: Pos) -> Result<(), PddlError> {
        match seen.insert(head.to_owned(), pos) {
            Some(first) => Err(self.err(
                pos,
                format!("duplicate {head} section (first at line {})", first.line),
            )),
            None => Ok(()),
        }
    }

    /// `(define (KIND name) sections...)`: returns the name and the sections. A problem given
    /// as the domain (or the reverse) is said to be one.
    fn define<'a>(&self, top: &'a SExpr, kind: &str) -> Result<(String, &'a [SExpr]), PddlError> {
        let items = self.list(top, "(define ...)")?;
        match items.first().and_then(SExpr::atom) {
            Some("define") => {}
            _ => return Err(self.err(top.pos(), "expected (define ...)")),
        }
        let header = items
            .get(1)
            .ok_or_else(|| self.err(top.pos(), format!("(define ...) is missing ({kind} NAME)")))?;
        let h = self.list(header, &format!("({kind} NAME)"))?;
        match (
            h.first().and_then(SExpr::atom),
            h.get(1).and_then(SExpr::atom),
            h.len(),
        ) {
            (Some(k), Some(name), 2) if k == kind => Ok((name.to_owned(), &items[2..])),
            (Some(k @ ("domain" | "problem")), _, _) if k != kind => Err(self.err(
                header.pos(),
                format!("expected ({kind} NAME), found ({k} ...): this is a {k}, not a {kind}"),
            )),
            _ => Err(self.err(header.pos(), format!("expected ({kind} NAME)"))),
        }
    }

    /// A typed list `a b - t c - u d` of names (`variables` says whether they must start
    /// with `?`): `(name, type, position)` in order; untyped names are `object`s.
    fn typed_list(
        &self,
        items: &[SExpr],
        variables: bool,
        mut resolve: impl FnMut(&str, Pos) -> Result<TypeId, PddlError>,
    ) -> Result<Vec<(String, TypeId, Pos)>, PddlError> {
        let mut out = Vec::new();
        let mut pending: Vec<(String, Pos)> = Vec::new();
        let mut i = 0;
        while i < items.len() {
            let e = &items[i];
            let s = self.atom(e, if variables { "a ?variable" } else { "a name" })?;
            if s == "-" {
                let t = items
                    .get(i + 1)
                    .ok_or_else(|| self.err(e.pos(), "'-' must be followed by a type"))?;
                if let Some(l) = t.list() {
                    if l.first().and_then(SExpr::atom) == Some("either") {
                        return Err(self.err(t.pos(), "'either' types are not supported"));
                    }
                }
                let tname = self.atom(t, "a type name")?;
                if pending.is_empty() {
                    return Err(self.err(e.pos(), "'-' with no names before it"));
                }
                let ty = resolve(tname, t.pos())?;
                out.extend(pending.drain(..).map(|(n, p)| (n, ty, p)));
                i += 2;
                continue;
            }
            if variables != s.starts_with('?') {
                return Err(self.err(
                    e.pos(),
                    if variables {
                        format!("expected a ?variable, found {s:?}")
                    } else {
                        format!("expected a name, found the variable {s:?}")
                    },
                ));
            }
            pending.push((s.to_owned(), e.pos()));
            i += 1;
        }
        out.extend(pending.into_iter().map(|(n, p)| (n, 0, p)));
        Ok(out)
    }
}

/// Parses a domain.
pub fn parse_domain(text: &str) -> Result<Domain, PddlError> {
    unlimited(parse_domain_within(text, &Limit::none()))
}

/// [`parse_domain`], giving up with [`ParseError::Expired`] once `limit` expires (asked as
/// the text is read: a huge file cannot outlast a time limit or a Ctrl-C).
pub fn parse_domain_within(text: &str, limit: &Limit) -> Result<Domain, ParseError> {
    let ctx = Ctx {
        source: Source::Domain,
    };
    let top = sexpr::parse_within(text, ctx.source, limit)?;
    let (name, sections) = ctx.define(&top, "domain")?;
    let mut d = Domain {
        name,
        requirements: Vec::new(),
        types: vec![Type {
            name: "object".into(),
            parent: None,
        }],
        constants: Vec::new(),
        predicates: Vec::new(),
        actions: Vec::new(),
    };
    let mut seen: HashMap<String, Pos> = HashMap::new();
    let mut names = Names::of(&d);
    let mut actions: HashMap<String, Pos> = HashMap::new();
    for sec in sections {
        let (head, rest) = ctx.section(sec, "a section like (:predicates ...)")?;
        if head != ":action" {
            ctx.once(&mut seen, head, sec.pos())?;
        }
        match head {
            ":requirements" => requirements(&ctx, rest, &mut d.requirements)?,
            ":types" => {
                types(&ctx, rest, &mut d)?;
                names.types = type_index(&d);
            }
            ":constants" => {
                let list = ctx.typed_list(rest, false, |t, p| type_ref(&ctx, &names, t, p))?;
                for (n, t, p) in list {
                    if !names.constants.insert(n.clone()) {
                        return Err(ParseError::Pddl(
                            ctx.err(p, format!("duplicate constant {n:?}")),
                        ));
                    }
                    d.constants.push((n, t));
                }
            }
            ":predicates" => {
                for pe in rest {
                    let p = predicate_decl(&ctx, &names, pe)?;
                    if names.predicates.contains_key(&p.name) {
                        return Err(ParseError::Pddl(
                            ctx.err(pe.pos(), format!("duplicate predicate {:?}", p.name)),
                        ));
                    }
                    names.predicates.insert(p.name.clone(), d.predicates.len());
                    d.predicates.push(p);
                }
            }
            ":action" => {
                let a = action(&ctx, &d, &names, sec, rest)?;
                if let Some(prev) = actions.insert(a.name.clone(), a.pos) {
                    return Err(ParseError::Pddl(ctx.err(
                        sec.pos(),
                        format!(
                            "duplicate action {:?} (first at line {})",
                            a.name, prev.line
                        ),
                    )));
                }
                d.actions.push(a);
            }
            ":functions" => {
                return Err(ParseError::Pddl(ctx.err(
                    sec.pos(),
                    "numeric functions (:functions) are not supported",
                )))
            }
            ":derived" => {
                return Err(ParseError::Pddl(
                    ctx.err(sec.pos(), "derived predicates are not supported"),
                ))
            }
            ":durative-action" => {
                return Err(ParseError::Pddl(
                    ctx.err(sec.pos(), "durative actions are not supported"),
                ))
            }
            ":constraints" => {
                return Err(ParseError::Pddl(
                    ctx.err(sec.pos(), "constraints are not supported"),
                ))
            }
            other => {
                return Err(ParseError::Pddl(
                    ctx.err(sec.pos(), format!("unknown domain section {other:?}")),
                ))
            }
        }
    }
    Ok(d)
}

fn requirements(ctx: &Ctx, items: &[SExpr], out: &mut Vec<String>) -> Result<(), PddlError> {
    for e in items {
        let r = ctx.atom(e, "a requirement like :strips")?;
        if UNSUPPORTED.contains(&r) {
            return Err(ctx.err(e.pos(), format!("requirement {r} is not supported")));
        }
        if !SUPPORTED.contains(&r) && !TOLERATED.contains(&r) {
            return Err(ctx.err(e.pos(), format!("unknown requirement {r:?}")));
        }
        out.push(r.to_owned());
    }
    Ok(())
}

fn types(ctx: &Ctx, items: &[SExpr], d: &mut Domain) -> Result<(), PddlError> {
    // Parents may be used before (or without) their own declaration: collect names first.
    let mut decls: Vec<(String, Option<String>, Pos)> = Vec::new();
    let mut pending: Vec<(String, Pos)> = Vec::new();
    let mut i = 0;
    while i < items.len() {
        let e = &items[i];
        let s = ctx.atom(e, "a type name")?;
        if s == "-" {
            let t = items
                .get(i + 1)
                .ok_or_else(|| ctx.err(e.pos(), "'-' must be followed by a type"))?;
            let parent = ctx.atom(t, "a parent type name")?;
            if pending.is_empty() {
                return Err(ctx.err(e.pos(), "'-' with no names before it"));
            }
            decls.extend(
                pending
                    .drain(..)
                    .map(|(n, p)| (n, Some(parent.to_owned()), p)),
            );
            i += 2;
            continue;
        }
        if s.starts_with('?') {
            return Err(ctx.err(
                e.pos(),
                format!("expected a type name, found the variable {s:?}"),
            ));
        }
        pending.push((s.to_owned(), e.pos()));
        i += 1;
    }
    decls.extend(pending.into_iter().map(|(n, p)| (n, None, p)));
    let mut index: HashMap<String, TypeId> = HashMap::from([("object".to_owned(), 0)]);
    let mut add = |name: &str, d: &mut Domain| -> TypeId {
        *index.entry(name.to_owned()).or_insert_with(|| {
            d.types.push(Type {
                name: name.to_owned(),
                parent: Some(0),
            });
            d.types.len() - 1
        })
    };
    let mut declared: HashMap<String, Pos> = HashMap::new();
    for (n, parent, p) in &decls {
        if n == "object" {
            if parent.is_some() {
                return Err(ctx.err(*p, "type object cannot have a parent"));
            }
            continue;
        }
        if let Some(first) = declared.insert(n.clone(), *p) {
            return Err(ctx.err(
                *p,
                format!("duplicate type {n:?} (first at line {})", first.line),
            ));
        }
        let t = add(n, d);
        let pt = add(parent.as_deref().unwrap_or("object"), d);
        d.types[t].parent = Some(pt);
    }
    // Reject cycles: every chain must reach object. Each type is walked over once: a walk
    // stops at a type already known to reach object, or at one on its own path (a cycle).
    const UNSEEN: u8 = 0;
    const ON_PATH: u8 = 1;
    const REACHES_OBJECT: u8 = 2;
    let mut state = vec![UNSEEN; d.types.len()];
    state[0] = REACHES_OBJECT;
    let mut path: Vec<TypeId> = Vec::new();
    for (n, _, p) in &decls {
        let mut t = index[n.as_str()];
        path.clear();
        while state[t] == UNSEEN {
            state[t] = ON_PATH;
            path.push(t);
            t = d.types[t].parent.unwrap_or(0);
        }
        if state[t] == ON_PATH {
            return Err(ctx.err(*p, format!("type {n:?} is part of a cycle of parent types")));
        }
        for &u in &path {
            state[u] = REACHES_OBJECT;
        }
    }
    Ok(())
}

fn type_ref(ctx: &Ctx, names: &Names, name: &str, pos: Pos) -> Result<TypeId, PddlError> {
    names
        .types
        .get(name)
        .copied()
        .ok_or_else(|| ctx.err(pos, format!("undefined type {name:?}")))
}

fn predicate_decl(ctx: &Ctx, names: &Names, e: &SExpr) -> Result<Predicate, PddlError> {
    let items = ctx.list(e, "a predicate declaration like (on ?x ?y)")?;
    let name = items
        .first()
        .ok_or_else(|| ctx.err(e.pos(), "empty predicate declaration"))?;
    let name = ctx.atom(name, "a predicate name")?;
    if name.starts_with('?')
        || name.starts_with(':')
        || name == "="
        || name == "not"
        || name == "and"
    {
        return Err(ctx.err(e.pos(), format!("{name:?} cannot be a predicate name")));
    }
    let params = ctx.typed_list(&items[1..], true, |t, p| type_ref(ctx, names, t, p))?;
    Ok(Predicate {
        name: name.to_owned(),
        params: params.into_iter().map(|p| p.1).collect(),
    })
}

fn action(
    ctx: &Ctx,
    d: &Domain,
    names: &Names,
    sec: &SExpr,
    rest: &[SExpr],
) -> Result<Action, PddlError> {
    let name = rest
        .first()
        .ok_or_else(|| ctx.err(sec.pos(), "(:action ...) is missing its name"))?;
    let name = ctx.atom(name, "an action name")?.to_owned();
    let mut a = Action {
        name,
        params: Vec::new(),
        pre: Vec::new(),
        add: Vec::new(),
        del: Vec::new(),
        pos: sec.pos(),
    };
    let mut i = 1;
    let mut seen: Vec<&str> = Vec::new();
    let mut pre_expr: Option<&SExpr> = None;
    let mut eff_expr: Option<&SExpr> = None;
    while i < rest.len() {
        let key = ctx.atom(&rest[i], "a keyword like :parameters")?;
        let value = rest
            .get(i + 1)
            .ok_or_else(|| ctx.err(rest[i].pos(), format!("{key} has no value")))?;
        if seen.contains(&key) {
            return Err(ctx.err(
                rest[i].pos(),
                format!("duplicate {key} in action {:?}", a.name),
            ));
        }
        seen.push(key);
        match key {
            ":parameters" => {
                let items = ctx.list(value, "a parameter list")?;
                let params = ctx.typed_list(items, true, |t, p| type_ref(ctx, names, t, p))?;
                let mut declared: HashSet<&str> = HashSet::new();
                for (n, _, p) in &params {
                    if !declared.insert(n) {
                        return Err(ctx.err(*p, format!("duplicate parameter {n} in action {:?}", a.name)));
                    }
                }
                a.params.extend(params.into_iter().map(|(n, t, _)| (n, t)));
            }
            ":precondition" => pre_expr = Some(value),
            ":effect" => eff_expr = Some(value),
            other => {
                return Err(ctx.err(
                    rest[i].pos(),
                    format!("unknown key {other:?} in action {:?} (expected :parameters, :precondition, :effect)", a.name),
                ))
            }
        }
        i += 2;
    }
    let params: HashMap<&str, usize> = a
        .params
        .iter()
        .enumerate()
        .map(|(i, p)| (p.0.as_str(), i))
        .collect();
    let scope = Scope::Action {
        domain: d,
        names,
        action: &a,
        params: &params,
    };
    let mut pre = Vec::new();
    if let Some(e) = pre_expr {
        condition(ctx, &scope, e, &mut pre)?;
    }
    let (mut add, mut del) = (Vec::new(), Vec::new());
    if let Some(e) = eff_expr {
        effect(ctx, &scope, e, &mut add, &mut del)?;
    }
    a.pre = pre;
    a.add = add;
    a.del = del;
    Ok(a)
}

/// What names in a formula refer to.
enum Scope<'a> {
    /// Inside an action: `?x` are its parameters, names are domain constants.
    Action {
        domain: &'a Domain,
        names: &'a Names,
        action: &'a Action,
        params: &'a HashMap<&'a str, usize>,
    },
    /// Inside a problem's `:init` or goal (`place` says which, for messages): names are
    /// objects (constants included).
    Problem {
        domain: &'a Domain,
        names: &'a Names,
        objects: &'a HashMap<String, u32>,
        place: &'static str,
    },
}

impl Scope<'_> {
    fn domain(&self) -> &Domain {
        match self {
            Scope::Action { domain, .. } | Scope::Problem { domain, .. } => domain,
        }
    }

    fn names(&self) -> &Names {
        match self {
            Scope::Action { names, .. } | Scope::Problem { names, .. } => names,
        }
    }

    fn term(&self, ctx: &Ctx, e: &SExpr) -> Result<Term, PddlError> {
        let s = ctx.atom(e, "a ?variable or an object name")?;
        match self {
            Scope::Action {
                names,
                action,
                params,
                ..
            } => {
                if s.starts_with('?') {
                    params.get(s).copied().map(Term::Param).ok_or_else(|| {
                        ctx.err(
                            e.pos(),
                            format!("undefined variable {s} in action {:?}", action.name),
                        )
                    })
                } else if names.constants.contains(s) {
                    Ok(Term::Object(s.to_owned()))
                } else {
                    Err(ctx.err(
                        e.pos(),
                        format!("unknown constant {s:?} (declare it in :constants)"),
                    ))
                }
            }
            Scope::Problem { objects, place, .. } => {
                if s.starts_with('?') {
                    Err(ctx.err(e.pos(), format!("free variable {s} in {place}")))
                } else if objects.contains_key(s) {
                    Ok(Term::Object(s.to_owned()))
                } else {
                    Err(ctx.err(e.pos(), format!("unknown object {s:?}")))
                }
            }
        }
    }

    fn atom(&self, ctx: &Ctx, e: &SExpr, items: &[SExpr]) -> Result<Atom, PddlError> {
        let name = ctx.atom(&items[0], "a predicate name")?;
        let d = self.domain();
        let pred = *self
            .names()
            .predicates
            .get(name)
            .ok_or_else(|| ctx.err(items[0].pos(), format!("unknown predicate {name:?}")))?;
        let arity = d.predicates[pred].params.len();
        if items.len() - 1 != arity {
            return Err(ctx.err(
                e.pos(),
                format!(
                    "predicate {name:?} takes {arity} argument(s), given {}",
                    items.len() - 1
                ),
            ));
        }
        let args = items[1..]
            .iter()
            .map(|a| self.term(ctx, a))
            .collect::<Result<_, _>>()?;
        Ok(Atom { pred, args })
    }
}

/// Flattens a precondition (or goal) into literals.
fn condition(ctx: &Ctx, scope: &Scope, e: &SExpr, out: &mut Vec<Literal>) -> Result<(), PddlError> {
    let items = ctx.list(e, "a condition")?;
    let Some(head) = items.first() else {
        return Ok(()); // () is the empty conjunction
    };
    let head_name = ctx.atom(head, "a predicate or connective")?;
    if let Some(why) = unsupported_construct(head_name) {
        return Err(ctx.err(e.pos(), why));
    }
    match head_name {
        "and" => {
            for c in &items[1..] {
                condition(ctx, scope, c, out)?;
            }
        }
        "not" => {
            if items.len() != 2 {
                return Err(ctx.err(e.pos(), "'not' takes exactly one literal"));
            }
            let inner = ctx.list(&items[1], "a literal inside 'not'")?;
            let inner_head = inner
                .first()
                .and_then(SExpr::atom)
                .ok_or_else(|| ctx.err(items[1].pos(), "expected a literal inside 'not'"))?;
            match inner_head {
                "=" => {
                    let (a, b) = equality(ctx, scope, &items[1], inner)?;
                    out.push(Literal::Neq(a, b));
                }
                "and" | "not" | "or" | "imply" | "exists" | "forall" => return Err(ctx.err(
                    items[1].pos(),
                    "only literals may be negated (no negated conjunctions or double negations)",
                )),
                _ => out.push(Literal::Neg(scope.atom(ctx, &items[1], inner)?)),
            }
        }
        "=" => {
            let (a, b) = equality(ctx, scope, e, items)?;
            out.push(Literal::Eq(a, b));
        }
        _ => out.push(Literal::Pos(scope.atom(ctx, e, items)?)),
    }
    Ok(())
}

fn equality(
    ctx: &Ctx,
    scope: &Scope,
    e: &SExpr,
    items: &[SExpr],
) -> Result<(Term, Term), PddlError> {
    if items.len() != 3 {
        return Err(ctx.err(e.pos(), "'=' takes exactly two arguments"));
    }
    Ok((scope.term(ctx, &items[1])?, scope.term(ctx, &items[2])?))
}

fn effect(
    ctx: &Ctx,
    scope: &Scope,
    e: &SExpr,
    add: &mut Vec<Atom>,
    del: &mut Vec<Atom>,
) -> Result<(), PddlError> {
    let items = ctx.list(e, "an effect")?;
    let Some(head) = items.first() else {
        return Ok(());
    };
    let head_name = ctx.atom(head, "a predicate or 'and'/'not'")?;
    if let Some(why) = unsupported_construct(head_name) {
        return Err(ctx.err(e.pos(), why));
    }
    match head_name {
        "and" => {
            for c in &items[1..] {
                effect(ctx, scope, c, add, del)?;
            }
        }
        "not" => {
            if items.len() != 2 {
                return Err(ctx.err(e.pos(), "'not' takes exactly one atom"));
            }
            let inner = ctx.list(&items[1], "an atom inside 'not'")?;
            if inner.is_empty() {
                return Err(ctx.err(items[1].pos(), "expected an atom inside 'not'"));
            }
            if inner[0].atom() == Some("=") {
                return Err(ctx.err(items[1].pos(), "equality cannot be an effect"));
            }
            del.push(scope.atom(ctx, &items[1], inner)?);
        }
        "=" => return Err(ctx.err(e.pos(), "equality cannot be an effect")),
        _ => add.push(scope.atom(ctx, e, items)?),
    }
    Ok(())
}

/// Parses a problem against its domain.
pub fn parse_problem(text: &str, domain: &Domain) -> Result<Problem, PddlError> {
    unlimited(parse_problem_within(text, domain, &Limit::none()))
}

/// [`parse_problem`], giving up with [`ParseError::Expired`] once `limit` expires.
pub fn parse_problem_within(
    text: &str,
    domain: &Domain,
    limit: &Limit,
) -> Result<Problem, ParseError> {
    let ctx = Ctx {
        source: Source::Problem,
    };
    let top = sexpr::parse_within(text, ctx.source, limit)?;
    let mut ticker = limit.ticker();
    let (name, sections) = ctx.define(&top, "problem")?;
    let mut p = Problem {
        name,
        domain_name: String::new(),
        objects: domain.constants.clone(),
        init: Vec::new(),
        goal_pos: Vec::new(),
        goal_neg: Vec::new(),
        goal_satisfiable: true,
    };
    let mut index: HashMap<String, u32> = p
        .objects
        .iter()
        .enumerate()
        .map(|(i, o)| (o.0.clone(), i as u32))
        .collect();
    let names = Names::of(domain);
    let mut seen: HashMap<String, Pos> = HashMap::new();
    let mut goal_expr: Option<&SExpr> = None;
    let mut init_expr: Option<&[SExpr]> = None;
    for sec in sections {
        let (head, rest) = ctx.section(sec, "a section like (:objects ...)")?;
        ctx.once(&mut seen, head, sec.pos())?;
        match head {
            ":domain" => {
                let dn = rest
                    .first()
                    .ok_or_else(|| ctx.err(sec.pos(), "(:domain NAME) is missing the name"))?;
                let dn = ctx.atom(dn, "a domain name")?;
                if dn != domain.name {
                    return Err(ParseError::Pddl(ctx.err(
                        rest[0].pos(),
                        format!(
                            "problem is for domain {dn:?} but the domain given is {:?}",
                            domain.name
                        ),
                    )));
                }
                p.domain_name = dn.to_owned();
            }
            ":requirements" => requirements(&ctx, rest, &mut Vec::new())?,
            ":objects" => {
                let list = ctx.typed_list(rest, false, |t, pos| type_ref(&ctx, &names, t, pos))?;
                for (n, t, pos) in list {
                    if index.contains_key(&n) {
                        return Err(ParseError::Pddl(ctx.err(pos, format!("duplicate object {n:?} (objects and domain constants share one namespace)"))));
                    }
                    index.insert(n.clone(), p.objects.len() as u32);
                    p.objects.push((n, t));
                }
            }
            ":init" => init_expr = Some(rest),
            ":goal" => {
                if rest.len() != 1 {
                    return Err(ParseError::Pddl(
                        ctx.err(sec.pos(), "(:goal ...) takes exactly one formula"),
                    ));
                }
                goal_expr = Some(&rest[0]);
            }
            ":metric" => {
                return Err(ParseError::Pddl(ctx.err(
                    sec.pos(),
                    "metrics are not supported (plans are not costed)",
                )))
            }
            other => {
                return Err(ParseError::Pddl(
                    ctx.err(sec.pos(), format!("unknown problem section {other:?}")),
                ))
            }
        }
    }
    if p.domain_name.is_empty() {
        return Err(ParseError::Pddl(
            ctx.err(top.pos(), "problem is missing (:domain NAME)"),
        ));
    }
    for e in init_expr.unwrap_or(&[]) {
        if ticker.tick() {
            return Err(ParseError::Expired);
        }
        let items = ctx.list(e, "an initial atom like (on a b)")?;
        let head = items
            .first()
            .and_then(SExpr::atom)
            .ok_or_else(|| ctx.err(e.pos(), "expected an initial atom like (on a b)"))?;
        match head {
            "not" => {
                return Err(ParseError::Pddl(ctx.err(e.pos(), "negative literals are not allowed in :init (it is a closed world: leave the atom out)")))
            }
            "=" => return Err(ParseError::Pddl(ctx.err(e.pos(), "numeric or equality facts in :init are not supported"))),
            "and" => return Err(ParseError::Pddl(ctx.err(e.pos(), "'and' is not allowed in :init: list the initial atoms one by one"))),
            _ => {}
        }
        let scope = Scope::Problem {
            domain,
            names: &names,
            objects: &index,
            place: ":init",
        };
        let atom = scope.atom(&ctx, e, items)?;
        p.init.push(ground(&atom, &index));
    }
    p.init.sort();
    p.init.dedup();
    let goal_expr =
        goal_expr.ok_or_else(|| ctx.err(top.pos(), "problem is missing (:goal ...)"))?;
    let mut lits = Vec::new();
    condition(
        &ctx,
        &Scope::Problem {
            domain,
            names: &names,
            objects: &index,
            place: "the goal",
        },
        goal_expr,
        &mut lits,
    )?;
    for l in lits {
        match l {
            Literal::Pos(a) => p.goal_pos.push(ground(&a, &index)),
            Literal::Neg(a) => p.goal_neg.push(ground(&a, &index)),
            Literal::Eq(a, b) => p.goal_satisfiable &= a == b,
            Literal::Neq(a, b) => p.goal_satisfiable &= a != b,
        }
    }
    Ok(p)
}

fn ground(a: &Atom, index: &HashMap<String, u32>) -> GroundAtom {
    GroundAtom {
        pred: a.pred,
        args: a
            .args
            .iter()
            .map(|t| match t {
                Term::Object(o) => index[o],
                Term::Param(_) => unreachable!("problem atoms have no parameters"),
            })
            .collect(),
    }
}
