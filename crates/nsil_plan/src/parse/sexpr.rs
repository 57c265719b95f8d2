//! S-expressions built from tokens with an explicit stack, so that no input, however deeply
//! nested, can overflow the call stack; nesting beyond [`MAX_DEPTH`] is an error.

use super::lexer::{tokens_within, Token};
use super::ParseError;
use crate::error::{PddlError, Pos, Source};
use crate::limit::Limit;

/// Deepest list nesting accepted (real domains stay below 20).
pub const MAX_DEPTH: usize = 256;

/// A symbol or a parenthesised list, with the position where it starts.
#[derive(Clone, Debug, PartialEq)]
pub enum SExpr {
    /// A lowercased symbol.
    Atom(String, Pos),
    /// A list; the position is its `(`.
    List(Vec<SExpr>, Pos),
}

impl SExpr {
    /// Where this expression starts.
    pub fn pos(&self) -> Pos {
        match self {
            SExpr::Atom(_, p) | SExpr::List(_, p) => *p,
        }
    }

    /// The symbol, if this is one.
    pub fn atom(&self) -> Option<&str> {
        match self {
            SExpr::Atom(s, _) => Some(s),
            SExpr::List(..) => None,
        }
    }

    /// The items, if this is a list.
    pub fn list(&self) -> Option<&[SExpr]> {
        match self {
            SExpr::List(items, _) => Some(items),
            SExpr::Atom(..) => None,
        }
    }

    /// A short description for error messages.
    pub fn describe(&self) -> String {
        match self {
            SExpr::Atom(s, _) => format!("{s:?}"),
            SExpr::List(items, _) => match items.first().and_then(SExpr::atom) {
                Some(head) => format!("a list starting with {head:?}"),
                None => "a list".into(),
            },
        }
    }
}

/// Parses exactly one top-level list.
pub fn parse(text: &str, source: Source) -> Result<SExpr, PddlError> {
    parse_within(text, source, &Limit::none()).map_err(|e| match e {
        ParseError::Pddl(e) => e,
        ParseError::Expired => unreachable!("no limit"),
    })
}

/// [`parse`], giving up with [`ParseError::Expired`] once `limit` expires.
pub fn parse_within(text: &str, source: Source, limit: &Limit) -> Result<SExpr, ParseError> {
    let mut stack: Vec<(Vec<SExpr>, Pos)> = Vec::new();
    let mut done: Option<SExpr> = None;
    let tokens = tokens_within(text, limit).ok_or(ParseError::Expired)?;
    let mut ticker = limit.ticker();
    for (tok, pos) in tokens {
        if ticker.tick() {
            return Err(ParseError::Expired);
        }
        if let Some(top) = &done {
            return Err(ParseError::Pddl(PddlError::new(
                source,
                pos,
                format!(
                    "unexpected text after the closing parenthesis of the definition at line {}",
                    top.pos().line
                ),
            )));
        }
        match tok {
            Token::Open => {
                if stack.len() >= MAX_DEPTH {
                    return Err(ParseError::Pddl(PddlError::new(
                        source,
                        pos,
                        format!("parentheses nested deeper than {MAX_DEPTH} levels"),
                    )));
                }
                stack.push((Vec::new(), pos));
            }
            Token::Close => {
                let Some((items, open)) = stack.pop() else {
                    return Err(ParseError::Pddl(PddlError::new(
                        source,
                        pos,
                        "unbalanced parenthesis: unexpected ')'",
                    )));
                };
                let list = SExpr::List(items, open);
                match stack.last_mut() {
                    Some((parent, _)) => parent.push(list),
                    None => done = Some(list),
                }
            }
            Token::Symbol(s) => match stack.last_mut() {
                Some((parent, _)) => parent.push(SExpr::Atom(s, pos)),
                None => {
                    return Err(ParseError::Pddl(PddlError::new(
                        source,
                        pos,
                        format!("expected '(' to start a definition, found {s:?}"),
                    )))
                }
            },
        }
    }
    if let Some((_, open)) = stack.last() {
        return Err(ParseError::Pddl(PddlError::new(
            source,
            *open,
            "unbalanced parenthesis: this '(' is never closed",
        )));
    }
    done.ok_or_else(|| {
        ParseError::Pddl(PddlError::new(
            source,
            Pos { line: 1, column: 1 },
            "empty input: expected a (define ...)",
        ))
    })
}
