"""``nsil serve``: the page for the human in the loop, on a project folder."""

from __future__ import annotations

import argparse
import time
from typing import Any


def _cmd_serve(args: argparse.Namespace) -> int:
    from nsil.web.server import start

    running = start(args.folder, host=args.host, port=args.port)
    print(f"serving {args.folder} at {running.url} (Ctrl-C stops)", flush=True)
    try:  # Ctrl-C ends it as it ends every command (exit status 130)
        while running.thread.is_alive():
            time.sleep(0.5)
    finally:
        running.stop()
    return 0


def add_address(p: argparse.ArgumentParser) -> None:
    """The page server's address options, shared by serve and explore --matcher page."""
    from nsil.cli.args import count

    p.add_argument("--host", default="127.0.0.1",
                   help="address to serve on (default: %(default)s, this machine only; any "
                   "other needs the token printed at start)")
    p.add_argument("--port", type=count(0, 65535), default=8765,
                   help="port (default: %(default)s; 0 takes a free one)")


def add_parsers(sub: Any) -> None:
    se = sub.add_parser("serve", help="serve the browser page on a project folder: graphs with "
                        "pictures, learned domains, evaluations and solved tasks")
    se.add_argument("folder", nargs="?", default=".",
                    help="the project folder (default: the current one); nothing outside it "
                    "is read")
    add_address(se)
    se.set_defaults(func=_cmd_serve)
