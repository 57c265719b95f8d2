//! Tokens of PDDL text with their positions. Symbols are lowercased (PDDL is
//! case-insensitive); `;` starts a comment that runs to the end of the line.

use crate::error::Pos;
use crate::limit::Limit;

/// A token.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Token {
    /// `(`
    Open,
    /// `)`
    Close,
    /// Any other run of non-space characters, lowercased: names, `?variables`, `:keywords`,
    /// `-`, numbers.
    Symbol(String),
}

/// Splits `text` into tokens with their 1-based positions.
#[cfg(test)]
pub fn tokens(text: &str) -> Vec<(Token, Pos)> {
    tokens_within(text, &Limit::none()).expect("no limit")
}

/// [`tokens`], giving up (`None`) once `limit` expires (asked every thousand tokens).
pub fn tokens_within(text: &str, limit: &Limit) -> Option<Vec<(Token, Pos)>> {
    let mut ticker = limit.ticker();
    let mut out = Vec::new();
    let mut line = 1usize;
    let mut col = 1usize;
    let mut chars = text.char_indices().peekable();
    while let Some((i, c)) = chars.next() {
        if ticker.tick() {
            return None;
        }
        let pos = Pos { line, column: col };
        match c {
            '\n' => {
                line += 1;
                col = 1;
                continue;
            }
            c if c.is_whitespace() => {}
            ';' => {
                // Comment: skip to the end of the line (the newline is handled above).
                while let Some(&(_, d)) = chars.peek() {
                    if d == '\n' {
                        break;
                    }
                    chars.next();
                    col += 1;
                }
            }
            '(' => out.push((Token::Open, pos)),
            ')' => out.push((Token::Close, pos)),
            _ => {
                let start = i;
                let mut end = i + c.len_utf8();
                while let Some(&(j, d)) = chars.peek() {
                    if d.is_whitespace() || d == '(' || d == ')' || d == ';' {
                        break;
                    }
                    end = j + d.len_utf8();
                    chars.next();
                    col += 1;
                }
                out.push((Token::Symbol(text[start..end].to_lowercase()), pos));
            }
        }
        col += 1;
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn positions_case_and_comments() {
        let t = tokens("(Define ; a comment (\n  (:Domain x))");
        let syms: Vec<_> = t
            .iter()
            .map(|(t, p)| (t.clone(), p.line, p.column))
            .collect();
        assert_eq!(
            syms,
            vec![
                (Token::Open, 1, 1),
                (Token::Symbol("define".into()), 1, 2),
                (Token::Open, 2, 3),
                (Token::Symbol(":domain".into()), 2, 4),
                (Token::Symbol("x".into()), 2, 12),
                (Token::Close, 2, 13),
                (Token::Close, 2, 14),
            ]
        );
    }
}
