"""pybullet, without its build banner on stdout.

pybullet's C code prints "pybullet build time: ..." through C stdio when a client
first connects; the line reaches stdout after Python's own output and would
break our rule that ``--json`` output ends with the JSON line.
"""

from __future__ import annotations

import contextlib
import os
import sys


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
        try:
            import ctypes

            ctypes.CDLL(None).fflush(None)  # push the banner out while stdout is /dev/null
        except OSError:
            pass
    finally:
        os.dup2(saved, fd)
        os.close(saved)
        os.close(devnull)


def connect(gui: bool = False):
    """A new pybullet client: ``(pybullet module, client id)``."""
    with _quiet_c_stdout():
        import pybullet as p

        cid = p.connect(p.GUI if gui else p.DIRECT)
    return p, cid
