"""Running the page's server (uvicorn) in the background of a command, or in front.

Local by default: bound to 127.0.0.1 the page needs no token. Any other address gets a
random token, printed with the address; requests without it are refused.
"""

from __future__ import annotations

import ipaddress
import secrets
import socket
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from nsil.errors import InputError
from nsil.web.matching import MatchingSession

LOCAL = "127.0.0.1"


def is_local(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def _bind(host: str, port: int) -> socket.socket:
    """The server's socket, bound here so that a port in use or an address not this
    machine's is one clear error (the server itself would log its own first)."""
    try:
        family, kind, proto, _, address = socket.getaddrinfo(host, port,
                                                             type=socket.SOCK_STREAM)[0]
    except socket.gaierror as e:
        raise InputError(f"cannot serve on {host!r}: {e.strerror}") from None
    sock = socket.socket(family, kind, proto)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind(address)
    except OSError as e:
        sock.close()
        raise InputError(f"cannot serve on {host}:{port}: {e.strerror}") from None
    return sock


@dataclass
class Running:
    """A server started by :func:`start`: its address and how to stop it."""

    url: str
    token: str | None
    server: Any
    thread: threading.Thread

    def stop(self) -> None:
        self.server.should_exit = True
        self.thread.join(timeout=10)


def start(
    root: str | Path,
    *,
    host: str = LOCAL,
    port: int = 0,
    session: MatchingSession | None = None,
    token: str | None = None,
) -> Running:
    """Serves the project folder ``root`` in a background thread; returns once it listens.
    ``port`` 0 takes a free one. A non-local ``host`` gets a token (``token``, or a new
    random one)."""
    import uvicorn

    from nsil.web.app import create_app

    if not is_local(host) and token is None:
        token = secrets.token_urlsafe(18)
    folder = Path(root)
    if not folder.is_dir():
        why = "is not a folder" if folder.exists() else "does not exist"
        raise InputError(f"the project folder {why}", path=str(folder))
    # Local: the Host header must name this server (filled in once the port is known).
    # Elsewhere the token guards it, and the host may be any name the machine has.
    allowed: list[str] | None = [] if is_local(host) else None
    app = create_app(folder, session=session, token=token, hosts=allowed)
    sock = _bind(host, port)
    config = uvicorn.Config(app, host=host, port=port, log_level="warning", access_log=False,
                            lifespan="off")
    server = uvicorn.Server(config)
    thread = threading.Thread(target=server.run, kwargs={"sockets": [sock]}, name="nsil-serve",
                              daemon=True)
    thread.start()
    deadline = time.monotonic() + 20
    while not server.started:
        if not thread.is_alive() or time.monotonic() > deadline:
            sock.close()
            raise InputError(f"could not serve on {host}:{port}")
        time.sleep(0.02)
    bound = sock.getsockname()[1]
    if allowed is not None:
        allowed.extend(f"{n}:{bound}" for n in sorted({host, "localhost", LOCAL}))
    shown = "localhost" if is_local(host) else host
    url = f"http://{shown}:{bound}/" + (f"?token={token}" if token else "")
    return Running(url, token, server, thread)
