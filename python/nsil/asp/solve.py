"""Running clingo in a child process, so that its time limit and Ctrl-C always hold.

clingo cannot be stopped while it grounds (``Control.ground`` has no time limit and does
not return to Python until it is done), and a hard signature can ground for minutes. The
program is therefore grounded and solved in a forked child that streams each model it
finds back over a pipe; the parent waits with the deadline and polls for signals, and
kills the child when the time is up or the user interrupts. Models cross the pipe as
symbol text and are parsed back with ``clingo.parse_term``.
"""

from __future__ import annotations

import multiprocessing
import signal
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

__all__ = ["Outcome", "solve"]

POLL = 0.05
"""Seconds between checks of the deadline (and, through Python, of Ctrl-C)."""


@dataclass
class Outcome:
    """How a solve ended: ``status`` is ``"unsat"``, ``"optimal"``, ``"model"`` (time ran out
    with a model), ``"sat"`` (a model, when only one was asked for) or ``"timeout"`` (time
    ran out without one)."""

    status: str
    symbols: list[Any] | None
    models: int


def _child(program: str, threads: int, first: bool, out: Any) -> None:
    """Grounds and solves ``program``, sending ``("model", [text, ...], cost)`` for each
    model and ``("done", unsatisfiable)`` at the end, or ``("error", text)``."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent handles Ctrl-C and kills us
    try:
        import clingo

        mode = ["--opt-mode=ignore", "--models=1"] if first else ["--opt-mode=opt"]
        ctl = clingo.Control(["--warn=none", f"--parallel-mode={max(1, threads)}", *mode])
        ctl.add("base", [], program)
        ctl.ground([("base", [])])

        def on_model(m: Any) -> None:
            out.send(("model", [str(s) for s in m.symbols(shown=True)], list(m.cost)))

        result = ctl.solve(on_model=on_model)
        out.send(("done", bool(result.unsatisfiable)))
    except BaseException as e:  # reported to the parent, never printed here
        out.send(("error", f"{type(e).__name__}: {e}"))
    finally:
        out.close()


def solve(
    program: str,
    threads: int,
    seconds: float,
    on_model: Callable[[list[int], int], None] | None = None,
    *,
    first: bool = False,
) -> Outcome:
    """The best model of ``program`` found within ``seconds``: clingo optimises in a child
    process that is killed at the deadline. ``on_model(cost, models)`` is called for each
    model as it arrives. With ``first``, the first model ends the solve (no optimisation:
    whether there is a model)."""
    import clingo

    method = "fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn"
    ctx: Any = multiprocessing.get_context(method)
    receive, send = ctx.Pipe(duplex=False)
    child = ctx.Process(target=_child, args=(program, threads, first, send), daemon=True)
    deadline = time.monotonic() + max(0.0, seconds)
    child.start()
    send.close()
    best: list[str] | None = None
    models = 0
    finished = unsat = False
    try:
        while not finished:
            left = deadline - time.monotonic()
            if left <= 0:
                break
            if not receive.poll(min(left, POLL)):
                continue
            try:
                message = receive.recv()
            except EOFError:
                from nsil.errors import InternalError

                raise InternalError(
                    f"clingo's process ended without an answer (exit status {child.exitcode}); "
                    "please report this"
                ) from None
            if message[0] == "model":
                best, models = message[1], models + 1
                if on_model is not None:
                    on_model(message[2], models)
            elif message[0] == "done":
                finished, unsat = True, message[1]
            else:
                from nsil.errors import InternalError

                raise InternalError(f"clingo failed: {message[1]}; please report this")
    finally:
        if child.is_alive():
            child.kill()
        child.join()
        receive.close()
    if finished and unsat:
        return Outcome("unsat", None, 0)
    if best is None:
        return Outcome("timeout", None, 0)
    symbols = [clingo.parse_term(s) for s in best]
    status = ("sat" if first else "optimal") if finished else "model"
    return Outcome(status, symbols, models)
