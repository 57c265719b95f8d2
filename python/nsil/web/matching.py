"""Matching through the page: the explorer's questions wait for a person's answers.

The explorer (or :func:`nsil.explore.graph_from_dataset`) runs in one thread and asks
:class:`PageMatcher` which known state a new snapshot shows; the web server's handlers run
in others and read the open question from the shared :class:`MatchingSession` and answer
it. Every answer goes to a journal file at once (atomic), keyed by the pictures' content,
so a run started again over the same snapshots (the same dataset, or the same seed) is
answered from the journal and asks only what was never answered: closing the browser or
stopping the command loses nothing.

Undo takes back the latest answer. The explorer has already acted on it, so the session
tells the running build to start over (:class:`Restart`); the journal then replays every
answer but the one taken back, and that question is asked again.
"""

from __future__ import annotations

import hashlib
import json
import os
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from nsil.errors import InputError, OutputError
from nsil.explore.matchers import ImageMatcher, Matcher, Snapshot

FORMAT = "nsil-matching"
VERSION = 1

SHOWN = 4
"""How many known states a question shows first (the image matcher's nearest)."""


class Restart(Exception):
    """An answer the running build acted on was taken back: build again from the journal."""


class Stopped(Exception):
    """The session was closed while a question waited for its answer."""


def picture_key(png: bytes) -> str:
    """A snapshot's identity in the journal: the hash of its picture."""
    return hashlib.sha256(png).hexdigest()[:32]


class Journal:
    """The answers given so far, in order: ``(snapshot key, key of the state it is the same
    as, or None for a new state)``; saved to ``path`` after every change."""

    def __init__(self, path: str | os.PathLike[str]) -> None:
        from nsil._atomic import refuse_special

        self.path = Path(path)
        refuse_special(self.path)
        self.answers: list[tuple[str, str | None]] = []
        if self.path.exists():
            self.answers = _read(self.path)

    def lookup(self, key: str) -> tuple[bool, str | None]:
        """``(answered, same_as)`` for a snapshot; the latest answer counts."""
        for k, same in reversed(self.answers):
            if k == key:
                return True, same
        return False, None

    def add(self, key: str, same_as: str | None) -> None:
        self.answers.append((key, same_as))
        self._save()

    def pop(self) -> tuple[str, str | None] | None:
        if not self.answers:
            return None
        last = self.answers.pop()
        self._save()
        return last

    def _save(self) -> None:
        from nsil._atomic import write_text

        body = {"format": FORMAT, "version": VERSION,
                "answers": [{"snapshot": k, "same_as": s} for k, s in self.answers]}
        write_text(self.path, json.dumps(body, indent=1) + "\n")


def _read(path: Path) -> list[tuple[str, str | None]]:
    """A journal's answers; anything else at ``path`` is refused (it is not ours to
    overwrite)."""
    try:
        body = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise OutputError(f"not a matching journal nsil wrote ({e})", path=str(path)) from None
    if not isinstance(body, dict) or body.get("format") != FORMAT:
        raise OutputError("the file is not a matching journal (nsil-matching); nsil does not "
                          "overwrite it", path=str(path))
    if body.get("version") != VERSION:
        raise InputError(f"matching journal version {body.get('version')!r}; this nsil reads "
                         f"version {VERSION}", path=str(path))
    out: list[tuple[str, str | None]] = []
    for i, a in enumerate(body.get("answers", [])):
        k, s = (a.get("snapshot"), a.get("same_as")) if isinstance(a, dict) else (None, None)
        if not isinstance(k, str) or not (s is None or isinstance(s, str)):
            raise InputError(f"answer {i + 1} of the matching journal is damaged", path=str(path))
        out.append((k, s))
    return out


@dataclass
class Question:
    """One open question: which of ``known`` (if any) shows the state ``snapshot`` shows."""

    id: int
    snapshot: Snapshot
    known: list[Snapshot]
    ranked: list[tuple[int, float]]
    """Indices into ``known`` with the image matcher's distance, nearest first."""
    answer: int | None = None
    answered: bool = False


@dataclass
class MatchingSession:
    """What the page and the build share: the open question, progress, the journal.

    ``total`` is the number of snapshots the build will look at, where known (a dataset's
    two ends per episode), for the progress line."""

    journal: Journal
    total: int | None = None
    question: Question | None = None
    seen: int = 0
    """Snapshots the current build has looked at."""
    states: int = 0
    asked: int = 0
    """Questions answered through the page in this run."""
    done: str | None = None
    """Set when the build finished: what it wrote."""
    restarts: int = 0
    _lock: threading.Condition = field(default_factory=threading.Condition)
    _next_id: int = 1
    _restart: bool = False
    _stopped: bool = False

    def status(self) -> dict[str, Any]:
        """What the page shows, as JSON."""
        with self._lock:
            q = self._open()
            return {
                "answered": len(self.journal.answers),
                "asked": self.asked,
                "seen": self.seen,
                "total": self.total,
                "states": self.states,
                "can_undo": bool(self.journal.answers) and self.done is None,
                "done": self.done,
                "restarts": self.restarts,
                "question": None if q is None else {
                    "id": q.id,
                    "known": len(q.known),
                    "ranked": [{"state": i, "distance": round(d, 5)} for i, d in q.ranked],
                },
            }

    def picture(self, which: str, index: int | None = None, question: int | None = None) -> bytes:
        """The open question's snapshot (``"question"``) or known state ``index``'s; with
        ``question``, only while that question is the open one."""
        with self._lock:
            q = self._open(question)
            if q is None:
                raise KeyError("that question is no longer open")
            if which == "question":
                return q.snapshot.png
            if index is None or not 0 <= index < len(q.known):
                raise KeyError(f"no known state {index}")
            return q.known[index].png

    def ask(self, snapshot: Snapshot, known: Sequence[Snapshot]) -> int | None:
        """Blocks until the page answers which of ``known`` shows ``snapshot``'s state."""
        meter = ImageMatcher()
        try:
            ranked = sorted(((i, meter.distance(snapshot, k)) for i, k in enumerate(known)),
                            key=lambda p: p[1])
        except InputError:  # pictures of other sizes: nothing to rank by
            ranked = [(i, 1.0) for i in range(len(known))]
        with self._lock:
            self._check()
            q = Question(self._next_id, snapshot, list(known), ranked)
            self._next_id += 1
            self.question = q
            self._lock.notify_all()
            while not q.answered:
                self._lock.wait(0.5)
                self._check()
            self.question = None
            return q.answer

    def answer(self, question: int, state: int | None) -> None:
        """The page's answer to ``question``: known state ``state``, or None for a new one.
        A stale question (answered from another tab, or taken back) raises KeyError; a
        state the question does not offer raises ValueError."""
        with self._lock:
            q = self._open(question)
            if q is None:
                raise KeyError("that question is no longer open (answered from another tab?)")
            if state is not None and not 0 <= state < len(q.known):
                raise ValueError(f"the question offers states 0 to {len(q.known) - 1}")
            same = None if state is None else picture_key(q.known[state].png)
            self.journal.add(picture_key(q.snapshot.png), same)
            q.answer, q.answered = state, True
            self.asked += 1
            self._lock.notify_all()

    def _open(self, question: int | None = None) -> Question | None:
        """The question waiting for its answer (if ``question`` is given: only if it is
        that one); the caller holds the lock."""
        q = self.question
        if q is None or q.answered or (question is not None and q.id != question):
            return None
        return q

    def undo(self) -> bool:
        """Takes back the latest answer; the build starts over. False if none was given."""
        with self._lock:
            if self.done is not None or self.journal.pop() is None:
                return False
            self._restart = True
            self._lock.notify_all()
            return True

    def begin(self) -> None:
        """A build starts (again) from the first snapshot."""
        with self._lock:
            self._restart = False
            self.seen = self.states = 0
            self.question = None

    def saw(self) -> None:
        """The build looks at one more snapshot."""
        with self._lock:
            self.seen += 1

    def found(self, states: int) -> None:
        """The build knows ``states`` states now."""
        with self._lock:
            self.states = states

    def stop(self) -> None:
        with self._lock:
            self._stopped = True
            self._lock.notify_all()

    def finish(self, what: str) -> None:
        with self._lock:
            self.done = what
            self._lock.notify_all()

    def _check(self) -> None:
        if self._stopped:
            raise Stopped("the matching page was closed")
        if self._restart:
            self.restarts += 1
            raise Restart

    def checkpoint(self) -> None:
        """Raises :class:`Restart` when an answer was taken back since the build began."""
        with self._lock:
            self._check()


class PageMatcher(Matcher):
    """A matcher whose answers come from the page (:class:`MatchingSession`), or from the
    journal where the same snapshot was answered before against the same known state."""

    def __init__(self, session: MatchingSession) -> None:
        self.session = session
        self._keys: dict[bytes, str] = {}
        """Picture keys by picture: every question compares against every known state."""

    def _key(self, png: bytes) -> str:
        key = self._keys.get(png)
        if key is None:
            key = self._keys[png] = picture_key(png)
        return key

    def find(self, s: Snapshot, known: Sequence[Snapshot]) -> int | None:
        """A known state with the very same picture is that state (nobody could tell them
        apart); else the journal's answer, if the state it names is known; else the page's."""
        sess = self.session
        sess.checkpoint()
        sess.saw()
        key = self._key(s.png)
        keys = [self._key(k.png) for k in known]
        answered, same = sess.journal.lookup(key)
        found: int | None
        if key in keys:
            found = keys.index(key)
        elif answered and (same is None or same in keys):
            found = None if same is None else keys.index(same)
        else:
            found = sess.ask(s, known)
        sess.found(len(known) + (found is None))
        return found

    def same(self, a: Snapshot, b: Snapshot) -> bool:
        return self.find(a, [b]) == 0


def build_with_page(session: MatchingSession, build: Any) -> Any:
    """Runs ``build()`` (which matches with a :class:`PageMatcher` on ``session``) until
    no answer it used was taken back."""
    while True:
        session.begin()
        try:
            return build()
        except Restart:
            time.sleep(0.05)
            continue
