"""Model folders: ``weights.safetensors`` (the tensors) + ``card.json`` (what they are); never pickle.

The card names the format and version and holds the SHA-256 of the weights file;
``card_sha256`` seals the card itself (its canonical JSON, which includes the
weights' checksum), so a model whose card or weights changed since it was saved is
refused, not half-loaded: swapping two class names in the card is caught. Both
files are read within size limits, and every float tensor must be finite.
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

from gesturefsm import jsonio
from gesturefsm.errors import ConfigError

WEIGHTS, CARD = "weights.safetensors", "card.json"
MAX_CARD_BYTES = 4 * 2**20  # cards are a few kB
MAX_WEIGHTS_BYTES = 512 * 2**20  # the largest model we train (knn templates of every recording) is ~20 MB
SEALED_SINCE = 2  # card versions from this one carry card_sha256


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


def read(model_dir: str | Path, fmt: str, version: int) -> tuple[dict, dict[str, "torch.Tensor"], Path]:
    """(card, tensors, card path) of a model folder, after checking sizes, format, version, both
    checksums and that every float tensor is finite."""
    import torch
    from safetensors import SafetensorError
    from safetensors.torch import load_file

    d = Path(model_dir)
    card_path, weights = d / CARD, d / WEIGHTS
    if not card_path.is_file() or not weights.is_file():
        raise ConfigError(f"not a model folder: needs {CARD} and {WEIGHTS}", str(d))
    card = jsonio.read_json(card_path, ConfigError, MAX_CARD_BYTES, what=CARD)
    if not isinstance(card, dict) or card.get("format") != fmt or card.get("version") != version:
        got = card.get("format") if isinstance(card, dict) else None
        ver = card.get("version") if isinstance(card, dict) else None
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
    try:
        size = weights.stat().st_size
        if size > MAX_WEIGHTS_BYTES:
            raise ConfigError(f"{size} bytes is over the model size limit of {MAX_WEIGHTS_BYTES}", str(weights))
        data = weights.read_bytes()
    except OSError as e:
        raise ConfigError(f"cannot read: {e.strerror}", str(weights)) from None
    if hashlib.sha256(data).hexdigest() != card.get("weights_sha256"):
        raise ConfigError(
            f"{WEIGHTS} does not match the card's weights_sha256 (changed or damaged since it was saved)", str(weights)
        )
    try:
        state = load_file(str(weights))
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
    return card.get("format") if isinstance(card, dict) else None
