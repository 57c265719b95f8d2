"""The browser page for the human in the loop (``nsil serve``, ``--matcher page``):
matching snapshots, the graph and domain, episodes. FastAPI and uvicorn are imported only
by the modules that serve (:mod:`nsil.web.app`, :mod:`nsil.web.server`)."""
