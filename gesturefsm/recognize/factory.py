"""One place that builds the live recognizer from a gesture file and trained model folders.

The rules are the base; each model folder's card names its kind in
:data:`~gesturefsm.recognize.kinds.RECOGNIZERS`, whose parts take the place of the
rules' (a static model names the pose, a dynamic model spots the dynamic gestures).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from gesturefsm.errors import ConfigError, RegistryError
from gesturefsm.recognize import modelcard
from gesturefsm.recognize.composed import FrameRecognizer
from gesturefsm.recognize.kinds import RULES, Parts, kind
from gesturefsm.recognize.rules.gestureset import GestureSet


def parts_of(model_dir: str | Path, want: str | None = None) -> Parts:
    """The parts the model in ``model_dir`` gives, by its card's ``format``; a format that names no
    kind is refused at the card with the closest kind's name. ``want`` (``"poses"``,
    ``"motions"``): a kind that does not give that part is refused at the card too."""
    # cheap checks first: a FIFO or /dev/zero in the folder is refused before a kind's import (torch, seconds)
    card, card_path = modelcard.check_files(model_dir)
    fmt = card.get("format")
    if fmt is None:
        raise ConfigError(f"{modelcard.CARD}: no format; the kind of model it holds must be named", str(card_path))
    try:
        build = kind(fmt)
    except RegistryError as e:
        raise ConfigError(f"{modelcard.CARD}: {e}", str(card_path)) from None
    if fmt == RULES:
        raise ConfigError(f"{modelcard.CARD}: format {RULES!r} needs no model folder", str(card_path))
    parts = build(Path(model_dir))
    if want is not None and getattr(parts, want) is None:
        what = {"poses": "static", "motions": "dynamic"}[want]
        raise ConfigError(f"{modelcard.CARD}: format {fmt!r} is no {what} model", str(card_path))
    return parts


def recognizer_for(gestures: GestureSet, models: Sequence[str | Path] = ()) -> FrameRecognizer:
    """The rules of ``gestures`` with each model of ``models`` in place of the part it gives."""
    parts = kind(RULES)(None)
    for m in models:
        parts = parts_of(m).over(parts)
    return FrameRecognizer(gestures, parts.poses, parts.motions)


def make_recognizer(
    gestures: GestureSet,
    static_model: str | Path | None = None,
    dynamic_model: str | Path | None = None,
    models: Sequence[str | Path] = (),
) -> FrameRecognizer:
    """The rules of ``gestures``; a trained static model in place of their static gestures;
    a trained dynamic model spotting gestures in place of their detectors (a model given in
    the other's place is refused at its card); then each of ``models``, told apart by its
    card, in place of the part it gives."""
    parts = kind(RULES)(None)
    for model, want in ((static_model, "poses"), (dynamic_model, "motions")):
        if model:
            parts = parts_of(model, want).over(parts)
    for model in models:
        parts = parts_of(model).over(parts)
    return FrameRecognizer(gestures, parts.poses, parts.motions)


def recognizer_for_model_dir(gestures: GestureSet, model: str | Path | None) -> FrameRecognizer:
    """``--model DIR`` as the CLI takes it: a static or a dynamic model folder, told apart by its card."""
    return recognizer_for(gestures, [model] if model else [])
