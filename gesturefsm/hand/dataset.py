"""Datasets on disk: ``DIR/<user>/<label>[#variant]-<rep>.<ext>``, native and leapjs alike."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import yaml

from gesturefsm.errors import ConfigError, DataError
from gesturefsm.hand.recording import EXT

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


def scan(root: str | Path) -> list[DataFile]:
    """Every recording under ``root``, sorted by user then file name."""
    root = Path(root)
    if not root.is_dir():
        raise DataError("not a directory", str(root))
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
    path = Path(path)
    try:
        doc = yaml.safe_load(path.read_text())
    except OSError as e:
        raise ConfigError(f"cannot read: {e.strerror}", str(path)) from None
    except yaml.YAMLError as e:
        line = e.problem_mark.line + 1 if getattr(e, "problem_mark", None) else None
        raise ConfigError(f"not valid YAML: {getattr(e, 'problem', e)}", str(path), line) from None
    if not isinstance(doc, dict) or not all(isinstance(k, str) and isinstance(v, str) for k, v in doc.items()):
        raise ConfigError("a label map is a mapping of dataset label: gesture name (or none)", str(path), 1)
    return doc
