"""Model folders: ``weights.safetensors`` (the tensors) + ``card.json`` (what they are); never pickle.

The card names the format and version, and holds the SHA-256 of the weights file,
so a model changed or damaged since it was saved is refused, not half-loaded.
"""

from __future__ import annotations

import hashlib
import json
import time
from pathlib import Path

import numpy as np
import torch

from gesturefsm.errors import ConfigError

WEIGHTS, CARD = "weights.safetensors", "card.json"


def write(out: str | Path, state: dict, card: dict) -> Path:
    """Save tensors (torch or numpy) and the card (``format``, ``version`` first) into folder ``out``."""
    from safetensors.torch import save_file

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    tensors = {k: (torch.as_tensor(v) if isinstance(v, np.ndarray) else v).detach().contiguous().clone()
               for k, v in state.items()}
    weights = out / WEIGHTS
    save_file(tensors, str(weights))
    card = {**card, "weights_sha256": hashlib.sha256(weights.read_bytes()).hexdigest(),
            "created": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
    (out / CARD).write_text(json.dumps(card, indent=2))
    return out


def read(model_dir: str | Path, fmt: str, version: int) -> tuple[dict, dict[str, torch.Tensor], Path]:
    """(card, tensors, card path) of a model folder, after checking format, version and checksum."""
    from safetensors import SafetensorError
    from safetensors.torch import load_file

    d = Path(model_dir)
    card_path, weights = d / CARD, d / WEIGHTS
    if not card_path.exists() or not weights.exists():
        raise ConfigError(f"not a model folder: needs {CARD} and {WEIGHTS}", str(d))
    try:
        card = json.loads(card_path.read_text())
    except json.JSONDecodeError as e:
        raise ConfigError(f"{CARD} is not valid JSON: {e.msg}", str(card_path), e.lineno) from None
    if not isinstance(card, dict) or card.get("format") != fmt or card.get("version") != version:
        got = card.get("format") if isinstance(card, dict) else None
        ver = card.get("version") if isinstance(card, dict) else None
        raise ConfigError(f"{CARD}: format {got!r} version {ver!r} is not {fmt!r} version {version}",
                          str(card_path))
    if hashlib.sha256(weights.read_bytes()).hexdigest() != card.get("weights_sha256"):
        raise ConfigError(f"{WEIGHTS} does not match the card's weights_sha256 "
                          "(changed or damaged since it was saved)", str(weights))
    try:
        state = load_file(str(weights))
    except (SafetensorError, OSError, ValueError) as e:
        raise ConfigError(f"cannot read the weights: {e}", str(weights)) from None
    return card, state, card_path


def format_of(model_dir: str | Path) -> str | None:
    """The card's ``format`` (None when there is no readable card: :func:`read` will say why)."""
    try:
        card = json.loads((Path(model_dir) / CARD).read_text())
    except (OSError, json.JSONDecodeError):
        return None
    return card.get("format") if isinstance(card, dict) else None
