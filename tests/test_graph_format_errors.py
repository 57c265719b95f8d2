"""A malformed graph file raises GraphFormatError saying where and why."""

from __future__ import annotations

import pickle
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from nsil import Graph
from nsil.errors import GraphFormatError, InputError, NsilError

HEAD = '{"format": "nsil-graph", "version": 1,\n'

CASES = [
    # (file content, line, column, reason fragment)
    ("", 1, 1, "end of input"),
    ("[1, 2]", 1, 1, "expected a JSON object"),
    (HEAD + ' "nodes": [{"id": "a"},]}', 2, 24, "expected a node object"),
    (HEAD + ' "nodes": [{"id": "a"}], "edges": [{"source": "a", "target": "b", "label": "M"}]}',
     2, 62, 'edge target "b" is not a node'),
    (HEAD + ' "nodes": [{"id": "a"},\n {"id": "a"}]}', 3, 9, 'duplicate node id "a"'),
    (HEAD + ' "nodes": [{"id": 3}]}', 2, 19, "node id must be a string"),
    (HEAD + ' "nodes": [{"name": "a"}]}', 2, 13, 'unknown key "name" in node'),
    (HEAD + ' "nodes": [{"id": "a"}], "edges": [{"source": "a", "target": "a"}]}',
     2, 36, 'edge is missing "label"'),
    ('{"format": "nsil-graph", "version": 7, "nodes": []}', 1, 37, "unsupported format version 7"),
    ('{"format": "other", "version": 1, "nodes": []}', 1, 12, '"format" must be "nsil-graph"'),
    ('{"format": "nsil-graph", "version": 1}', 1, 1, 'missing the "nodes" key'),
    (HEAD + ' "nodes": [{"id": "a", "attrs": [1]}]}', 2, 33, '"attrs" must be an object'),
    (HEAD + ' "nodes": [{"id": "a\\q"}]}', 2, 21, "invalid escape"),
    (HEAD + ' "nodes": [{"id": "a"}]} trailing', 2, 26, "unexpected content"),
    (HEAD + ' "nodes": [{"id": "a"}], "attrs": {"x": 01}}', 2, 41, "malformed number"),
    (HEAD + ' "nodes": [{"id": "unterminated}]}', 2, 19, "unterminated string"),
]


@pytest.mark.parametrize(("text", "line", "column", "reason"), CASES)
def test_malformed_file(tmp_path: Path, text: str, line: int, column: int, reason: str) -> None:
    path = tmp_path / "bad.json"
    path.write_text(text)
    with pytest.raises(GraphFormatError) as info:
        Graph.load(path)
    e = info.value
    assert (e.line, e.column) == (line, column), e
    assert reason in e.reason
    assert e.path == str(path)
    assert str(e).startswith(f"{path}:{line}:{column}: ")
    assert isinstance(e, InputError) and isinstance(e, NsilError) and isinstance(e, ValueError)


def test_from_json_names_no_file() -> None:
    with pytest.raises(GraphFormatError) as info:
        Graph.from_json("{")
    assert info.value.path is None
    assert str(info.value).startswith("<string>:1:2: ")


def test_deep_nesting_is_rejected_not_crashing() -> None:
    text = HEAD + ' "attrs": {"x": ' + "[" * 200_000 + "]" * 200_000 + '}, "nodes": []}'
    with pytest.raises(GraphFormatError, match="nested deeper"):
        Graph.from_json(text)


def test_missing_file() -> None:
    with pytest.raises(FileNotFoundError, match=r"no-such\.json"):
        Graph.load("no-such.json")


def test_errors_pickle() -> None:
    e = GraphFormatError("bad thing", path="x.json", line=3, column=4)
    f = pickle.loads(pickle.dumps(e))
    assert (type(f), f.reason, f.path, f.line, f.column, str(f)) == (
        GraphFormatError, "bad thing", "x.json", 3, 4, "x.json:3:4: bad thing")


@settings(max_examples=500, deadline=None)
@given(st.text(max_size=300))
def test_arbitrary_text_never_escapes_as_anything_but_graph_format_error(text: str) -> None:
    try:
        g = Graph.from_json(text)
    except GraphFormatError as e:
        # The position is inside the text (or just past the end of its line) and said.
        lines = text.split("\n")
        assert e.line is not None and e.column is not None and e.reason
        assert 1 <= e.line <= len(lines) and 1 <= e.column <= len(lines[e.line - 1]) + 1
        assert str(e).startswith(f"<string>:{e.line}:{e.column}: ")
    else:
        assert Graph.from_json(g.to_json()).to_json() == g.to_json()
