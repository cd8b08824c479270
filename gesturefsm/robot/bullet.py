"""pybullet, without its build banner on stdout or stderr.

pybullet's module prints "pybullet build time: ..." at import. The wheel we use
writes it to stderr at once, which broke the rule that bad input gives exactly one
line ``file:line: message`` on stderr; builds that write it through a C stdio buffer
of their own put it on stdout when the process exits, after the ``--json`` line
(``fflush`` from Python cannot reach that buffer). So the first import and connect
run with fds 1 and 2 on /dev/null, and at exit, once Python has flushed its own
output, fd 1 is pointed at /dev/null again before C's exit handlers flush a banner.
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
def _quiet_c_output():
    """fds 1 and 2 on /dev/null for the duration (each only if it is a real file descriptor)."""
    saved = []
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
                fd = stream.fileno()
            except (AttributeError, OSError, ValueError):  # no real stream (captured): nothing to protect
                continue
            saved.append((fd, os.dup(fd)))
            os.dup2(devnull, fd)
        yield
    finally:
        for fd, copy in saved:
            os.dup2(copy, fd)
            os.close(copy)
        os.close(devnull)


def connect(gui: bool = False):
    """A new pybullet client: ``(pybullet module, client id)``."""
    global _registered
    if not _registered:
        atexit.register(_silence_stdout_at_exit)
        _registered = True
    with _quiet_c_output():
        import pybullet as p

        cid = p.connect(p.GUI if gui else p.DIRECT)
    return p, cid


def load_urdf(p, path: str, cid: int, **kw) -> int:
    """``p.loadURDF`` with pybullet's importer warnings (a URDF's odd inertia, a missing
    ``<inertial>``) kept off stdout and stderr: they are not ours to print, and would break
    ``--json``'s one object on stdout."""
    with _quiet_c_output():
        return p.loadURDF(path, physicsClientId=cid, **kw)


def body_indices(p, body: int, cid: int) -> tuple[dict[str, int], dict[str, int]]:
    """A loaded URDF's joint indices by joint name and by child link name (a link's index is its
    joint's): pybullet numbers them in its own order, so code finds them by name."""
    info = [p.getJointInfo(body, k, physicsClientId=cid) for k in range(p.getNumJoints(body, physicsClientId=cid))]
    return {i[1].decode(): i[0] for i in info}, {i[12].decode(): i[0] for i in info}
