"""One place that builds the live recognizer from a gesture file and optional trained models."""

from __future__ import annotations

from pathlib import Path

from gesturefsm.recognize.rules.gestureset import GestureSet


def make_recognizer(
    gestures: GestureSet, static_model: str | Path | None = None, dynamic_model: str | Path | None = None
):
    """The rules of ``gestures``; a trained static model in place of their static gestures;
    a trained dynamic model spotting gestures in place of their detectors."""
    from gesturefsm.recognize.rules.deterministic import DeterministicRecognizer

    recognizer = None
    if static_model:
        from gesturefsm.recognize.static import model as staticmodel
        from gesturefsm.recognize.static.live import learned_recognizer

        recognizer = learned_recognizer(staticmodel.load(static_model), gestures)
    if dynamic_model:
        from gesturefsm.recognize.dynamic import formats as dynamicformats
        from gesturefsm.recognize.dynamic.spotter import SpottingRecognizer

        base = recognizer or DeterministicRecognizer(gestures)
        recognizer = SpottingRecognizer(base, dynamicformats.load(dynamic_model))
    return recognizer or DeterministicRecognizer(gestures)


def recognizer_for_model_dir(gestures: GestureSet, model: str | Path | None):
    """``--model DIR`` as the CLI takes it: a static or a dynamic model folder, told apart by its card."""
    if not model:
        return make_recognizer(gestures)
    from gesturefsm.recognize import modelcard

    modelcard.check_files(model)  # a FIFO or /dev/zero in the folder: refused before torch's import (seconds)
    from gesturefsm.recognize.dynamic import formats as dynamicformats

    if dynamicformats.is_dynamic(model):
        return make_recognizer(gestures, dynamic_model=model)
    return make_recognizer(gestures, static_model=model)
