"""The page's web application (FastAPI): the matching questions, the outputs of a project
folder (graphs with their pictures, learned domains, evaluations and solved tasks).

Safety, in order of the checks: the Host header must name the address served (a web page
elsewhere cannot reach a local server by renaming itself, "DNS rebinding"); where a token
was set (any non-local bind) every request must carry it (the page's first load passes it
in the address and it stays as a cookie); requests that change something must carry the
``X-Nsil`` header, which a form or image on another site cannot send without the browser
asking the server first (and it says no). Files are named by ids the server listed
(:mod:`nsil.web.project`), never by a path from the browser.
"""

from __future__ import annotations

import hmac
from pathlib import Path
from typing import Any

from fastapi import FastAPI, HTTPException, Request
from fastapi.responses import FileResponse, JSONResponse, PlainTextResponse, Response
from fastapi.staticfiles import StaticFiles
from pydantic import BaseModel, ConfigDict, Field

from nsil.web.matching import MatchingSession
from nsil.web.project import Project

STATIC = Path(__file__).parent / "static"
COOKIE = "nsil_token"


class Answer(BaseModel):
    """An answer from the page: the question it answers and the known state it names
    (``null``: a new state)."""

    model_config = ConfigDict(extra="forbid")
    question: int = Field(ge=1)
    state: int | None = Field(default=None, ge=0, le=1_000_000)


def create_app(
    root: str | Path,
    *,
    session: MatchingSession | None = None,
    token: str | None = None,
    hosts: list[str] | None = None,
) -> FastAPI:
    """The application serving the project folder ``root`` (and the matching ``session``,
    if one runs). ``hosts``: the Host header values accepted (None: any, for tests)."""
    project = Project(Path(root))
    project.scan()
    app = FastAPI(title="nsil", docs_url=None, redoc_url=None, openapi_url=None)

    @app.middleware("http")
    async def guard(request: Request, call_next: Any) -> Response:
        if hosts is not None and request.headers.get("host", "") not in hosts:
            return PlainTextResponse("unknown host", status_code=421)
        if token is not None:
            given = request.query_params.get("token") or request.cookies.get(COOKIE) or ""
            if not hmac.compare_digest(given.encode(), token.encode()):
                return PlainTextResponse(
                    "this page needs the token nsil serve printed (add ?token=...)",
                    status_code=401)
        if request.method not in ("GET", "HEAD") and request.headers.get("x-nsil") != "1":
            return PlainTextResponse("missing X-Nsil header", status_code=403)
        response: Response = await call_next(request)
        if token is not None and request.query_params.get("token") == token:
            response.set_cookie(COOKIE, token, httponly=True, samesite="strict")
        response.headers["X-Content-Type-Options"] = "nosniff"
        response.headers["Cache-Control"] = "no-store"
        return response

    @app.get("/")
    def index() -> FileResponse:
        return FileResponse(STATIC / "index.html", media_type="text/html")

    app.mount("/static", StaticFiles(directory=STATIC), name="static")

    def read(output: str, kind: str) -> dict[str, Any]:
        try:
            return project.read(output, kind)
        except KeyError as e:
            raise HTTPException(404, str(e.args[0])) from None
        except (OSError, ValueError) as e:
            raise HTTPException(422, f"{output}: {e}") from None

    def beside(output: str, kind: str, name: str, *, shown: bool = True) -> Path | None:
        """The file beside an output; one outside the project is refused (403) where the
        file itself is asked for (``shown``), and counts as absent within another answer."""
        try:
            return project.beside(output, kind, name)
        except KeyError:
            if not shown:
                return None
            raise HTTPException(403, f"{name} lies outside the project") from None

    def png(path: Path | None, missing: str) -> FileResponse:
        if path is None:
            raise HTTPException(404, missing)
        return FileResponse(path, media_type="image/png")

    def report(output: str) -> tuple[str, dict[str, Any], list[Any]]:
        """An evaluation or solve report: its kind, content and tasks (an evaluation's
        ``episodes``, a solve report's ``tasks``)."""
        kind = project.kind(output)
        if kind not in ("evaluation", "episodes"):
            raise HTTPException(404, f"no evaluation or solved tasks {output!r}")
        body = read(output, kind)
        tasks = body.get("episodes") or body.get("tasks") or []
        return kind, body, tasks if isinstance(tasks, list) else []

    @app.get("/api/outputs")
    def outputs() -> dict[str, Any]:
        found = project.scan()
        return {"root": project.root.name, "matching": session is not None,
                "outputs": [{"id": k, "kind": v} for k, v in found.items()]}

    @app.get("/api/graph")
    def graph(id: str) -> dict[str, Any]:
        body = read(id, "graph")
        nodes = []
        for n in body.get("nodes", []):
            attrs = n.get("attrs", {}) if isinstance(n, dict) else {}
            nodes.append({"id": str(n.get("id")), "init": bool(attrs.get("init")),
                          "detected": attrs.get("detected"),
                          "picture": isinstance(attrs.get("snapshot"), str)})
        edges = [{"source": str(e.get("source")), "target": str(e.get("target")),
                  "label": str(e.get("label")),
                  "entities": (e.get("attrs") or {}).get("entities", [])}
                 for e in body.get("edges", []) if isinstance(e, dict)]
        return {"id": id, "attrs": body.get("attrs", {}), "nodes": nodes, "edges": edges}

    @app.get("/api/graph/picture")
    def graph_picture(id: str, node: str) -> FileResponse:
        body = read(id, "graph")
        for n in body.get("nodes", []):
            if isinstance(n, dict) and str(n.get("id")) == node:
                snap = (n.get("attrs") or {}).get("snapshot")
                if isinstance(snap, str) and snap.endswith(".png"):
                    return png(beside(id, "graph", snap), f"no picture of node {node!r}")
        raise HTTPException(404, f"no picture of node {node!r}")

    @app.get("/api/domain")
    def domain(id: str) -> dict[str, Any]:
        body = read(id, "domain")
        pddl = beside(id, "domain", "domain.pddl", shown=False)
        text = pddl.read_text() if pddl is not None else None
        return {"id": id, "pddl": text, "predicates": body.get("predicates", []),
                "actions": body.get("actions", []),
                "instances": [{"objects": i.get("objects", []),
                               "valuations": i.get("valuations", {})}
                              for i in body.get("instances", []) if isinstance(i, dict)]}

    @app.get("/api/episodes")
    def episodes(id: str) -> dict[str, Any]:
        kind, body, tasks = report(id)
        return {"id": id, "format": body.get("format"),
                "summary": body.get("summary") or body.get("rows") or [],
                "failure_causes": body.get("failure_causes", {}),
                "tasks": [_task(t) for t in tasks if isinstance(t, dict)],
                "plot": beside(id, kind, "results.png", shown=False) is not None}

    @app.get("/api/episodes/plot")
    def episodes_plot(id: str) -> FileResponse:
        kind, _, _ = report(id)
        return png(beside(id, kind, "results.png"), "no plot beside it")

    @app.get("/api/episodes/picture")
    def episodes_picture(id: str, task: int, op: int, which: str) -> FileResponse:
        """An operator's picture before (``start``) or after (``end``) it, as the report
        names it (a path relative to the report, which must stay inside the project)."""
        if which not in ("start", "end") or task < 0 or op < 0:
            raise HTTPException(404, "no such picture")
        kind, _, tasks = report(id)
        try:
            name = tasks[task]["operators"][op]["pictures"][which == "end"]
        except (KeyError, IndexError, TypeError):
            raise HTTPException(404, "no such picture") from None
        if not isinstance(name, str) or not name.endswith(".png"):
            raise HTTPException(404, "no such picture")
        return png(beside(id, kind, name), "the picture is missing")

    def live() -> MatchingSession:
        if session is None:
            raise HTTPException(404, "no matching runs in this server")
        return session

    @app.get("/api/matching")
    def matching() -> dict[str, Any]:
        return {"active": session is not None, **(session.status() if session else {})}

    @app.get("/api/matching/picture")
    def matching_picture(which: str, index: int | None = None,
                         question: int | None = None) -> Response:
        if which not in ("question", "state"):
            raise HTTPException(422, "which is 'question' or 'state'")
        try:
            png = live().picture(which, index, question)
        except KeyError as e:
            raise HTTPException(409, str(e.args[0])) from None
        return Response(png, media_type="image/png")

    @app.post("/api/matching/answer")
    def answer(a: Answer) -> dict[str, Any]:
        try:
            live().answer(a.question, a.state)
        except KeyError as e:
            raise HTTPException(409, str(e.args[0])) from None
        except ValueError as e:
            raise HTTPException(422, str(e)) from None
        return live().status()

    @app.post("/api/matching/undo")
    def undo() -> JSONResponse:
        if not live().undo():
            raise HTTPException(409, "nothing to take back")
        return JSONResponse(live().status())

    return app


def _task(t: dict[str, Any]) -> dict[str, Any]:
    """One task of an evaluation or of solved tasks, in one shape for the page."""
    ops = []
    for o in t.get("operators", []):
        if isinstance(o, dict):
            row = {k: o.get(k) for k in ("label", "args", "success", "expected", "reached",
                                         "limited")}
            row["pictures"] = isinstance(o.get("pictures"), list) and len(o["pictures"]) == 2
            ops.append(row)
    kind = " ".join(str(t[k]) for k in ("size", "kind") if t.get(k))
    return {"kind": kind, "start": t.get("start"),
            "goal": t.get("goal"), "success": bool(t.get("success")),
            "reason": t.get("reason") or "", "plans": t.get("plans"),
            "misses": [str(m) for m in t.get("misses") or []], "operators": ops}
