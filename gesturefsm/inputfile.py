"""Input files opened so that no file can hang a reader or fill its memory.

Every loader reads its file through here: recordings and their journals, SHREC'17
listings and skeletons, leapjs JSON, YAML, model cards, label maps and weights.
A path is opened without blocking (a FIFO would otherwise wait forever for a
writer), must be a regular file once open (``/dev/zero``, a FIFO, a device, a
folder, or a link to one of them is refused), and its size is checked against the
caller's limit before a byte is read; the read itself stops one byte past the
limit, so a file that grows while it is read cannot get past it either. A sparse
giant (512 MB of holes) is refused by its size, in microseconds. Text that is not
UTF-8 is one error naming the file and the line of the first bad byte.
"""

from __future__ import annotations

import fcntl
import os
import stat
from pathlib import Path
from typing import BinaryIO

from gesturefsm.errors import ConfigError, DataError

_KINDS = (
    (stat.S_ISDIR, "a folder"),
    (stat.S_ISFIFO, "a FIFO (named pipe)"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISSOCK, "a socket"),
)


def _kind(mode: int) -> str:
    return next((name for test, name in _KINDS if test(mode)), "not a regular file")


def open_regular(
    path: str | Path, max_bytes: int, error: type[ConfigError] = DataError, what: str = "file"
) -> tuple[BinaryIO, int]:
    """``(binary file, size)`` of ``path`` once it is known to be a regular file of at most
    ``max_bytes``; anything else is ``error`` naming the file (``what`` says what was expected:
    "recording", "YAML file")."""
    where = str(path)
    try:
        # O_NONBLOCK: opening a FIFO for reading waits for a writer; without it `replay fifo.npz` hangs
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | os.O_CLOEXEC)
    except FileNotFoundError:
        raise error("no such file", where) from None
    except OSError as e:
        raise error(f"cannot read: {e.strerror}", where) from None
    try:
        st = os.fstat(fd)  # of what was opened, not of the name (which may be swapped meanwhile)
        if not stat.S_ISREG(st.st_mode):
            raise error(f"is {_kind(st.st_mode)}, not a {what}", where)
        if st.st_size > max_bytes:
            raise error(f"{st.st_size} bytes is over the size limit of {max_bytes} for a {what}", where)
        fcntl.fcntl(fd, fcntl.F_SETFL, fcntl.fcntl(fd, fcntl.F_GETFL) & ~os.O_NONBLOCK)
        return os.fdopen(fd, "rb"), st.st_size
    except BaseException:
        os.close(fd)
        raise


def read_bytes(path: str | Path, max_bytes: int, error: type[ConfigError] = DataError, what: str = "file") -> bytes:
    """The bytes of the regular file ``path``, at most ``max_bytes`` of them (see :func:`open_regular`)."""
    fh, _ = open_regular(path, max_bytes, error, what)
    try:
        with fh:
            data = fh.read(max_bytes + 1)  # a file growing while it is read stops here
    except OSError as e:
        raise error(f"cannot read: {e.strerror}", str(path)) from None
    if len(data) > max_bytes:
        raise error(f"over the size limit of {max_bytes} bytes for a {what} (it grew while read)", str(path))
    return data


def decode_text(data: bytes, where: str, error: type[ConfigError] = DataError) -> str:
    """``data`` as UTF-8 text; a bad byte is ``error`` naming ``where`` and the byte's line."""
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        line = data.count(b"\n", 0, e.start) + 1
        raise error(f"not UTF-8 text (byte {e.start})", where, line) from None


def read_text(path: str | Path, max_bytes: int, error: type[ConfigError] = DataError, what: str = "file") -> str:
    """The UTF-8 text of the regular file ``path`` of at most ``max_bytes`` (see :func:`read_bytes`)."""
    return decode_text(read_bytes(path, max_bytes, error, what), str(path), error)
