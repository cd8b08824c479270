"""Datasets on disk: ``DIR/<user>/<label>[#variant]-<rep>.<ext>``, native and leapjs alike.

A folder may hold what a crash left: half-written recordings (``*.npz.part``, see
:mod:`gesturefsm.hand.recording`) and files that do not read (a truncated copy).
Loading a folder reports each on stderr and skips it; it never breaks the rest.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from gesturefsm import shipped
from gesturefsm.errors import ConfigError, DataError, content_errors
import sys

from gesturefsm.hand.recording import EXT, PART, load_any
from gesturefsm.yamlio import KEY_LINES, LINE, load_yaml, short, strip_lines

RECORDING_EXTS = (EXT, ".json")


@dataclass(frozen=True)
class DataFile:
    """One recording on disk: its path, user, label, and the variant and repetition its name gives."""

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


def person_files(root: str | Path) -> list[DataFile]:
    """The recordings of one person's folder (``<label>-<rep>.<ext>`` files, the folder's name the
    user), or, when it holds ``<user>/`` folders instead, of the whole dataset (:func:`scan`)."""
    root = Path(root)
    if not root.is_dir():
        raise DataError("not a directory", str(root))
    own = sorted(f for f in root.iterdir() if f.is_file() and f.suffix in RECORDING_EXTS)
    if own:
        return [DataFile(f, root.name, *parse_name(f.stem)) for f in own]
    return scan(root)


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
        return [
            DataFile(q.path, f"subject_{q.subject}", q.label(classes), f"finger_{q.finger}", str(q.essai)) for q in seqs
        ]
    out = []
    for user_dir in sorted(p for p in root.iterdir() if p.is_dir()):
        for f in sorted(user_dir.iterdir()):
            if f.name.endswith((EXT + PART, EXT + ".tmp")):
                report(
                    f"{f}: skipped: a half-written recording (gesturefsm record --recover {root} "
                    "keeps its complete chunks)"
                )
                continue
            if f.suffix in RECORDING_EXTS and f.is_file():
                label, variant, rep = parse_name(f.stem)
                out.append(DataFile(f, user_dir.name, label, variant, rep))
    if not out:
        if any(root.glob("gesture_*/finger_*")):
            raise DataError(
                f"a SHREC'17 / DHG folder without its listing: put its {shrec.LISTING_GLOB} "
                "(one line a sequence) at the top",
                str(root),
            )
        raise DataError(f"no recordings ({' or '.join(RECORDING_EXTS)}) in <user>/ folders", str(root))
    return out


@content_errors()
def report(line: str) -> None:
    """A file skipped while loading a folder: one line on stderr (the human channel)."""
    print(line, file=sys.stderr)


def read_file(f: DataFile) -> tuple[list, dict] | None:
    """A dataset file's frames and header, or None (reported) when it does not read: a folder
    with one damaged file still loads."""
    try:
        return load_any(f.path)
    except DataError as e:
        report(f"{e}: skipped")
        return None


class LabelMap(dict):
    """A label map (dataset label -> gesture name or ``none``) that remembers its file and each
    label's line, so a mapping to no known gesture is named where it is written."""

    path: str | None = None
    lines: dict[str, int] = {}


def map_line(label_map: dict[str, str], label: str) -> tuple[str, int | None]:
    """The file and line that map ``label`` (``<label map>`` for a map given as a plain dict)."""
    if isinstance(label_map, LabelMap) and label_map.path:
        return label_map.path, label_map.lines.get(label)
    return "<label map>", None


def load_label_map(path: str | Path | None) -> dict[str, str]:
    """A YAML mapping dataset label -> gesture name or ``none`` (a :class:`LabelMap`)."""
    if path is None:
        return {}
    path = shipped.resolve(path)
    doc = load_yaml(path)
    if not isinstance(doc, dict):
        raise ConfigError("a label map is a mapping of dataset label: gesture name (or none)", str(path), 1)
    out = {}
    for k, v in strip_lines(doc).items():
        if not isinstance(v, str):
            raise ConfigError(
                f"label {short(k)} must map to a gesture name or none, got {short(v)}",
                str(path),
                doc.get(KEY_LINES, {}).get(k, doc.get(LINE)),
            )
        out[str(k)] = v
    found = LabelMap(out)
    found.path, found.lines = str(path), {str(k): n for k, n in doc.get(KEY_LINES, {}).items()}
    return found


def check_labels_seen(label_map: dict[str, str], files: list[DataFile], root: str | Path, strict: bool = True) -> None:
    """A :class:`ConfigError` at the map's line for a label no file in ``files`` has (a misspelt
    label would otherwise map nothing, silently); not ``strict``: a line on stderr for each (a
    dataset-wide map read on one person, who may lack a pose, as mmhgr's user_13 lacks two)."""
    seen = sorted({f.label for f in files})
    for label in label_map:
        if label not in seen:
            file, line = map_line(label_map, label)
            e = ConfigError(
                f"label map names {label!r}, which no recording in {root} has (labels there: {', '.join(seen)})",
                file,
                line,
            )
            if strict:
                raise e
            report(f"{e}: ignored")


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
