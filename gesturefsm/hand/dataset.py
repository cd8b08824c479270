"""Datasets on disk: ``DIR/<user>/<label>[#variant]-<rep>.<ext>``, native and leapjs alike."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from gesturefsm.errors import ConfigError, DataError
from gesturefsm.hand.recording import EXT
from gesturefsm.yamlio import LINE, load_yaml, strip_lines

RECORDING_EXTS = (EXT, ".json")


@dataclass(frozen=True)
class DataFile:
    path: Path
    user: str
    label: str
    variant: str | None
    rep: str | None


def parse_name(stem: str) -> tuple[str, str | None, str | None]:
    """``label#variant-rep`` -> (label, variant, rep); label is the part before ``#`` or the last ``-``."""
    rep = None
    base = stem
    if "-" in stem:
        head, _, tail = stem.rpartition("-")
        if tail.isdigit():
            base, rep = head, tail
    if "#" in base:
        label, _, variant = base.partition("#")
        return label, variant or None, rep
    return base, None, rep


def scan(root: str | Path, classes: int = 14) -> list[DataFile]:
    """Every recording under ``root``, sorted by user then file name; a SHREC'17 / DHG folder
    (one with a ``*_gestures.txt`` listing) gives its listed sequences, labelled with
    ``classes`` (14 or 28) names."""
    root = Path(root)
    if not root.is_dir():
        raise DataError("not a directory", str(root))
    from gesturefsm.hand import shrec

    if (listing := shrec.listing_of(root)) is not None:
        shrec.check_classes(classes)
        seqs = sorted(shrec.read_listing(listing), key=lambda q: (q.subject, q.gesture, q.finger, q.essai))
        return [DataFile(q.path, f"subject_{q.subject}", q.label(classes), f"finger_{q.finger}", str(q.essai))
                for q in seqs]
    out = []
    for user_dir in sorted(p for p in root.iterdir() if p.is_dir()):
        for f in sorted(user_dir.iterdir()):
            if f.suffix in RECORDING_EXTS and f.is_file():
                label, variant, rep = parse_name(f.stem)
                out.append(DataFile(f, user_dir.name, label, variant, rep))
    if not out:
        raise DataError(f"no recordings ({' or '.join(RECORDING_EXTS)}) in <user>/ folders", str(root))
    return out


def load_label_map(path: str | Path | None) -> dict[str, str]:
    """A YAML mapping dataset label -> gesture name or ``none``."""
    if path is None:
        return {}
    doc = load_yaml(path)
    if not isinstance(doc, dict):
        raise ConfigError("a label map is a mapping of dataset label: gesture name (or none)", str(path), 1)
    out = {}
    for k, v in strip_lines(doc).items():
        if not isinstance(v, str):
            raise ConfigError(f"label {k!r} must map to a gesture name or none, got {v!r}", str(path), doc.get(LINE))
        out[str(k)] = v
    return out


def select_users(files: list[DataFile], users: str | None, exclude: str | None = None) -> list[DataFile]:
    """Keep the files of ``users`` (comma-separated), drop those of ``exclude``."""
    known = sorted({f.user for f in files})
    for spec, flag in ((users, "--users"), (exclude, "--exclude-users")):
        for u in (spec or "").split(","):
            if u and u not in known:
                raise ConfigError(f"no user {u!r} in the data (users: {', '.join(known)})", flag)
    keep = set(users.split(",")) if users else set(known)
    keep -= set((exclude or "").split(","))
    return [f for f in files if f.user in keep]
