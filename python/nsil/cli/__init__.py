"""The ``nsil`` command line.

Subcommands import what they need when they run, so ``nsil --help``, ``nsil plan`` and the
graph commands start fast. Exit status: 0 success, 1 no plan (or an invalid plan, or no
domain within the learner's bounds), 2 bad input.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence

__all__ = ["main"]


def _version() -> str:
    from nsil import __version__

    return __version__


def _parser() -> argparse.ArgumentParser:
    from nsil.cli.args import Parser

    p = Parser(
        prog="nsil",
        description="Neuro-symbolic imitation learning: graphs of demonstrated states, "
        "learned PDDL domains, planning and learned skills.",
    )
    p.add_argument("--version", action="version", version=f"nsil {_version()}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", required=True)

    from nsil.cli import demo, envs, graph, learn, plan, serve, skills, solve

    for group in (demo, plan, learn, envs, skills, solve, graph, serve):
        group.add_parsers(sub)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``nsil`` console script; returns the exit status: 0 done, 1 no
    result (no plan, no domain, an invalid plan, a time limit, an interrupt, a bug), 2 bad
    input. Every failure is one line on standard error (``NSIL_TRACEBACK=1`` adds the
    traceback of a bug). Interrupted as the program (``argv`` None), it exits at once, with
    the outputs already cleaned up."""
    from nsil import errors

    def say(message: str) -> None:
        sys.stderr.write(f"nsil: error: {message}\n")

    try:
        args = _parser().parse_args(argv)
        return int(args.func(args))
    except BrokenPipeError:  # the reader went away (`nsil graph dot G | head`): stop quietly
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    except KeyboardInterrupt:
        return _exit_interrupted(argv, say)
    except (errors.PlanningError, errors.TimeLimitExceeded) as e:
        say(f"no plan: {e}" if isinstance(e, errors.PlanningError) else f"time limit: {e}")
        return 1
    except errors.InvalidPlan as e:
        say(f"invalid plan: {e}")
        return 1
    except errors.DomainNotFound as e:
        say(f"no domain: {e}")
        return 1
    except errors.NoResult as e:
        say(f"no result: {e}")
        return 1
    except errors.InternalError as e:
        say(str(e))
        return 1
    except (errors.InputError, errors.GraphError) as e:
        say(str(e))
        return 2
    except OSError as e:
        say(_os_message(e))
        return 2
    except Exception as e:  # a bug: one line, and the traceback on request
        if _interrupted(e):  # Ctrl-C inside compiled code (numba) comes back wrapped
            return _exit_interrupted(argv, say)
        import os

        if os.environ.get("NSIL_TRACEBACK"):
            import traceback

            traceback.print_exc()
        say(
            f"internal error: {type(e).__name__}: {e} (a bug in nsil: please report it; "
            "NSIL_TRACEBACK=1 shows where)"
        )
        return 1


def _interrupted(e: BaseException) -> bool:
    """Whether ``e`` is Ctrl-C in disguise: a ``KeyboardInterrupt`` that compiled code (a
    numba function in robosuite's controller) passed on as the cause of a ``SystemError``."""
    seen: set[int] = set()
    cause: BaseException | None = e
    while cause is not None and id(cause) not in seen:
        if isinstance(cause, KeyboardInterrupt):
            return True
        seen.add(id(cause))
        cause = cause.__cause__ or cause.__context__
    return False


def _exit_interrupted(argv: Sequence[str] | None, say: Callable[[str], None]) -> int:
    """Reports Ctrl-C (the outputs are already cleaned up: every staged file is dropped as
    the stack unwinds). Run as the program (``argv`` None), it exits at once, skipping the
    seconds of tearing down MuJoCo and torch."""
    say("interrupted; no output was written beyond what is complete")
    if argv is None:
        sys.stdout.flush()
        sys.stderr.flush()
        import os

        os._exit(130)
    return 130


def _os_message(e: OSError) -> str:
    """``path: reason`` for a failed file operation."""
    if e.filename is not None and e.strerror:
        return f"{e.filename}: {e.strerror}"
    return str(e)


if __name__ == "__main__":
    sys.exit(main())
