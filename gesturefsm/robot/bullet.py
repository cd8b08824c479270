"""pybullet, without its build banner on stdout.

pybullet's module prints "pybullet build time: ..." at import through a C stdio
buffer of its own, which reaches stdout only when the process exits: after our
last line, breaking the rule that ``--json`` output ends with the JSON line (and
``fflush`` from Python cannot reach that buffer). So the first import runs with
fd 1 on /dev/null, and at exit, once Python has flushed its own output, fd 1 is
pointed at /dev/null again before C's exit handlers flush the banner.
"""

from __future__ import annotations

import atexit
import contextlib
import os
import sys

_registered = False


def _silence_stdout_at_exit() -> None:
    try:
        sys.stdout.flush()
        sys.stderr.flush()
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, 1)
    except (OSError, ValueError, AttributeError):
        pass


@contextlib.contextmanager
def _quiet_c_stdout():
    sys.stdout.flush()
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):  # no real stdout (captured): nothing to protect
        yield
        return
    saved = os.dup(fd)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, fd)
        yield
    finally:
        os.dup2(saved, fd)
        os.close(saved)
        os.close(devnull)


def connect(gui: bool = False):
    """A new pybullet client: ``(pybullet module, client id)``."""
    global _registered
    if not _registered:
        atexit.register(_silence_stdout_at_exit)
        _registered = True
    with _quiet_c_stdout():
        import pybullet as p

        cid = p.connect(p.GUI if gui else p.DIRECT)
    return p, cid
