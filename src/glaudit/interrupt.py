"""Ctrl-C that the solver cannot swallow.

CasADi checks for Python signals while it integrates and, when one arrives, can consume the
``KeyboardInterrupt`` and carry on, so that a command interrupted inside a replay would run to
its end. The command line installs :func:`handler` for SIGINT; it records the request before
raising, and :func:`check`, called after every solver call, raises it again where the solver
left it unraised."""
from __future__ import annotations

import threading

requested = threading.Event()


def handler(signum, frame) -> None:
    """SIGINT: remember the request, then interrupt as Python's default handler does."""
    requested.set()
    raise KeyboardInterrupt


def check() -> None:
    """Raise ``KeyboardInterrupt`` if an interrupt was requested (and not yet delivered)."""
    if requested.is_set():
        raise KeyboardInterrupt
