"""Model folders: ``weights.safetensors`` (the tensors) + ``card.json`` (what they are); never pickle.

The card names the format and version and holds the SHA-256 of the weights file;
``card_sha256`` is a checksum of the card itself (its canonical JSON, which includes
the weights' checksum), so a model whose card or weights were damaged or changed by
accident since it was saved (a half-copied folder, a card edited by hand, another
model's weights dropped in) is refused, not half-loaded. It is not a signature: no
key is involved, so whoever can write the folder can recompute both checksums.
That is the intended boundary (docs/model-format.md says why): a model folder is
trusted as much as the behaviour and robot files beside it, which command the arm
directly. Both files are read as regular files within size limits, the card's
fields are type-checked before use, and every float tensor must be finite.
"""

from __future__ import annotations

import hashlib
import json
import time
from pathlib import Path

import numpy as np
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # torch is imported where a model is read, not with this module
    import torch

import math

from gesturefsm import inputfile, jsonio
from gesturefsm.errors import ConfigError

WEIGHTS, CARD = "weights.safetensors", "card.json"
MAX_CARD_BYTES = 4 * 2**20  # cards are a few kB
MAX_WEIGHTS_BYTES = 512 * 2**20  # the largest model we train (knn templates of every recording) is ~20 MB
SEALED_SINCE = 2  # card versions from this one carry card_sha256
_SHA256_HEX = frozenset("0123456789abcdef")


def _canonical(card: dict) -> bytes:
    return json.dumps(
        {k: v for k, v in card.items() if k != "card_sha256"}, sort_keys=True, separators=(",", ":"), allow_nan=False
    ).encode()


def seal(card: dict) -> dict:
    """The card with ``card_sha256`` over everything else in it (the weights' checksum included)."""
    return {**card, "card_sha256": hashlib.sha256(_canonical(card)).hexdigest()}


def write(out: str | Path, state: dict, card: dict) -> Path:
    """Save tensors (torch or numpy) and the card (``format``, ``version`` first) into folder ``out``."""
    import torch  # here, not at the top: every command line imports this module (5 s of torch at load)
    from safetensors.torch import save_file

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    tensors = {
        k: (torch.as_tensor(v) if isinstance(v, np.ndarray) else v).detach().contiguous().clone()
        for k, v in state.items()
    }
    weights = out / WEIGHTS
    save_file(tensors, str(weights))
    card = seal(
        {
            **card,
            "weights_sha256": hashlib.sha256(weights.read_bytes()).hexdigest(),
            "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        }
    )
    (out / CARD).write_text(json.dumps(card, indent=2, allow_nan=False))
    return out


def check_files(model_dir: str | Path) -> tuple[dict, Path]:
    """(card, card path) of a model folder whose two files are regular files within their limits and
    whose card's common fields have their types; cheap (no torch), so a command can call it before
    importing what loads the model, and a FIFO or /dev/zero is refused in milliseconds."""
    d = Path(model_dir)
    card_path, weights = d / CARD, d / WEIGHTS
    if not card_path.exists() or not weights.exists():  # what is there but no regular file: inputfile says what
        raise ConfigError(f"not a model folder: needs {CARD} and {WEIGHTS}", str(d))
    card = jsonio.read_json(card_path, ConfigError, MAX_CARD_BYTES, what=CARD)
    if not isinstance(card, dict):
        raise ConfigError(f"{CARD} must be a JSON object, got a {type(card).__name__}", str(card_path))
    _check_types(card, card_path)
    fh, _ = inputfile.open_regular(weights, MAX_WEIGHTS_BYTES, ConfigError, "model")
    fh.close()  # read() reads it, once, for its checksum and its tensors
    return card, card_path


def read(model_dir: str | Path, fmt: str, version: int) -> tuple[dict, dict[str, "torch.Tensor"], Path]:
    """(card, tensors, card path) of a model folder, after checking sizes, format, version, both
    checksums and that every float tensor is finite."""
    import torch
    from safetensors import SafetensorError
    from safetensors.torch import load as load_tensors

    card, card_path = check_files(model_dir)
    weights = Path(model_dir) / WEIGHTS
    if card.get("format") != fmt or card.get("version") != version:
        got, ver = card.get("format"), card.get("version")
        if got == fmt and isinstance(ver, int) and not isinstance(ver, bool) and ver < SEALED_SINCE <= version:
            raise ConfigError(
                f"{CARD}: version {ver} cards carry no checksum of their own, so a changed card "
                f"could not be detected (version {SEALED_SINCE} seals it): train the model again",
                str(card_path),
            )
        raise ConfigError(f"{CARD}: format {got!r} version {ver!r} is not {fmt!r} version {version}", str(card_path))
    try:
        sealed = hashlib.sha256(_canonical(card)).hexdigest() == card.get("card_sha256")
    except ValueError:  # allow_nan=False: cannot happen after jsonio, which refuses NaN
        sealed = False
    if not sealed:
        raise ConfigError(
            f"{CARD} does not match its card_sha256 (edited or damaged since it was saved)", str(card_path)
        )
    data = inputfile.read_bytes(weights, MAX_WEIGHTS_BYTES, ConfigError, "model")
    if hashlib.sha256(data).hexdigest() != card.get("weights_sha256"):
        raise ConfigError(
            f"{WEIGHTS} does not match the card's weights_sha256 (changed or damaged since it was saved)", str(weights)
        )
    try:
        state = load_tensors(data)  # the bytes just checked, not the file read again
    except (SafetensorError, OSError, ValueError) as e:
        raise ConfigError(f"cannot read the weights: {e}", str(weights)) from None
    for name, t in state.items():
        if not t.is_floating_point():
            continue
        # gpytorch keeps its constraints' open ends as +-inf; nothing else may be infinite, nothing NaN
        bound = name.endswith(("_constraint.upper_bound", "_constraint.lower_bound"))
        if bool(torch.isnan(t).any()) or (not bound and not bool(torch.isfinite(t).all())):
            raise ConfigError(f"tensor {name!r} holds non-finite values (NaN or inf)", str(weights))
    return card, state, card_path


def _is_sha256(v) -> bool:
    return isinstance(v, str) and len(v) == 64 and set(v) <= _SHA256_HEX


# the fields every card has: what each must be, checked before anything compares or hashes them
_FIELD_TYPES = {
    "format": ("a string", lambda v: isinstance(v, str)),
    "version": ("an integer", lambda v: isinstance(v, int) and not isinstance(v, bool)),
    "card_sha256": ("a SHA-256 hex string", _is_sha256),
    "weights_sha256": ("a SHA-256 hex string", _is_sha256),
}


def _check_types(card: dict, card_path: Path) -> None:
    """Refuse a card whose common fields have the wrong type (a ``"format": []`` would otherwise
    reach a dictionary lookup); a missing one is left to the checks that need it."""
    for key, (kind, ok) in _FIELD_TYPES.items():
        if card.get(key) is not None and not ok(card[key]):
            raise ConfigError(f"{CARD}: {key} must be {kind}, got {short(card[key])}", str(card_path))


# the calibration a card may carry: a softmax temperature outside this makes every probability 0 or 1
# (1e300 fired the wrong gesture), a margin fit or a reject threshold beyond these is no calibration
TEMPERATURE = (1e-3, 1e3)
MARGIN_FIT = 1e3  # |a|, |b| of p = sigmoid(a * margin + b)
REJECT = 1e6  # the largest badness a reject threshold may be


def number(
    v,
    what: str,
    card_path: Path,
    *,
    positive: bool = False,
    lo: float | None = None,
    hi: float | None = None,
    optional: bool = False,
) -> float | None:
    """A card's number ``what``: finite, > 0 with ``positive``, within [lo, hi]; ``optional`` allows null."""
    if v is None and optional:
        return None
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise ConfigError(f"{CARD}: {what} must be a finite number, got {short(v)}", str(card_path))
    v = float(v)
    if positive and v <= 0:
        raise ConfigError(f"{CARD}: {what} must be positive, got {v:g}", str(card_path))
    if (lo is not None and v < lo) or (hi is not None and v > hi):
        raise ConfigError(f"{CARD}: {what} must be within [{lo:g}, {hi:g}], got {v:g}", str(card_path))
    return v


def short(v) -> str:
    """``repr(v)``, cut to 40 characters: error messages never print a whole tree."""
    text = repr(v)
    return text if len(text) <= 40 else text[:37] + "..."


def classes(card: dict, card_path: Path) -> list[str]:
    """The card's class names: a non-empty list of distinct, non-empty strings."""
    c = card.get("classes")
    if not isinstance(c, list) or not c or not all(isinstance(x, str) and x for x in c) or len(set(c)) != len(c):
        raise ConfigError(f"{CARD}: classes must be a list of distinct names, got {short(c)}", str(card_path))
    return list(c)


def format_of(model_dir: str | Path) -> str | None:
    """The card's ``format`` (None when there is no readable card: :func:`read` will say why)."""
    try:
        card = jsonio.read_json(Path(model_dir) / CARD, ConfigError, MAX_CARD_BYTES)
    except ConfigError:
        return None
    fmt = card.get("format") if isinstance(card, dict) else None
    return fmt if isinstance(fmt, str) else None  # a list would reach a registry lookup: read() says why
