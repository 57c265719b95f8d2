//! The IPC plan reader reads every piece of the text: each malformed shape is an error with
//! its line and column, never a silently ignored tail.

use nsil_plan::{parse_plan, Step};

fn steps(text: &str) -> Vec<String> {
    parse_plan(text)
        .unwrap_or_else(|e| panic!("{text:?}: {e}"))
        .into_iter()
        .map(|Step { action, args }| {
            format!(
                "{action}{}",
                args.iter().map(|a| format!(" {a}")).collect::<String>()
            )
        })
        .collect()
}

#[test]
fn well_formed_plans() {
    assert_eq!(
        steps("; cost = 2\n0: (MOVE d1 d2 peg2)\n1:(move d2 peg1 peg3) ; ok\n"),
        ["move d1 d2 peg2", "move d2 peg1 peg3"]
    );
    // Several steps on one line, steps across lines, CRLF line ends, no steps at all.
    assert_eq!(steps("(a) (b x)\r\n(c\n  y z)"), ["a", "b x", "c y z"]);
    assert!(steps("").is_empty() && steps("  ; only a comment\n\n").is_empty());
    assert_eq!(steps("(flip) ; (not a step: a comment)"), ["flip"]);
}

#[test]
fn every_malformed_piece_is_an_error_with_line_and_column() {
    let cases: &[(&str, (usize, usize), &str)] = &[
        ("(a) (garbage", (1, 5), "never closed"),
        ("(a)\n(b))", (2, 4), "unexpected ')'"),
        ("(a)\n  ()", (2, 3), "empty step ()"),
        ("(a (b c))", (1, 4), "a list inside a step"),
        (
            "(a)\nmove d1 d2",
            (2, 1),
            "expected a step like (move a b), found \"move\"",
        ),
        ("(a) trailing", (1, 5), "found \"trailing\""),
        ("(a)garbage", (1, 4), "found \"garbage\""),
        ("step1: (a)", (1, 1), "found \"step1:\""),
        ("(é x) ü", (1, 7), "found \"ü\""),
        ("(a\n ; comment\n", (1, 1), "never closed"),
    ];
    let mut bad = Vec::new();
    for &(text, (line, column), reason) in cases {
        match parse_plan(text) {
            Err(e) if (e.pos.line, e.pos.column) == (line, column) && e.reason.contains(reason) => {
            }
            other => bad.push(format!("{text:?} -> {other:?}")),
        }
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}
