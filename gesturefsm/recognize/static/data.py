"""Datasets for learned static recognizers: recordings -> pose features, labels, users.

Time series (thesis 6.4.1) are turned into samples one of three ways: ``middle``
(the middle frame), ``mean`` (the mean of the middle 80%), or ``every:K`` (every
K-th frame). Files of independent frames (``"static": true``) give every frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gesturefsm.errors import OptionError
from gesturefsm.hand.dataset import DataFile, read_file
from gesturefsm.hand.pipeline import HandPipeline
from gesturefsm.recognize.static.poseset import FEATURE_SET, pose_features


@dataclass
class StaticData:
    """A static dataset: pose features (N, F), the processed rows they came from, labels and users."""

    x: np.ndarray  # (N, F) pose features, not standardised
    rows: np.ndarray  # (N, F_all) processed-frame rows (for the deterministic recognizer)
    labels: list[str]
    users: list[str]


def parse_timeseries(text: str) -> tuple[str, int]:
    """``middle``, ``mean`` or ``every:K`` as (how, K); anything else is an :class:`OptionError`."""
    if text in ("middle", "mean"):
        return text, 0
    if text.startswith("every:"):
        try:
            k = int(text[6:])
        except ValueError:
            k = 0
        if k >= 1:
            return "every", k
    raise OptionError("timeseries", f"must be middle, mean or every:K, got {text!r}")


def load_static(
    files: list[DataFile],
    label_map: dict[str, str],
    timeseries: str = "every:10",
    side: str = "right",
    feature_set: str = FEATURE_SET,
) -> StaticData:
    """Pose features of the ``side`` hand from each recording, labels mapped by ``label_map``; a
    recording of frames in time gives its middle, its mean or every K-th frame (``timeseries``)."""
    how, k = parse_timeseries(timeseries)
    xs, rows, labels, users = [], [], [], []
    for f in files:
        label = label_map.get(f.label, f.label)
        got = read_file(f)
        if got is None:
            continue
        frames = got[0]
        vals = [s.processed[side].values for s in HandPipeline().run(frames) if side in s.processed]
        if not vals:
            continue
        v = np.array(vals)
        independent = all(fr.independent for fr in frames)
        if not independent:
            if how == "middle":
                v = v[len(v) // 2][None]
            elif how == "mean":
                cut = len(v) // 10
                v = v[cut : len(v) - cut or None].mean(0, keepdims=True)
            else:
                v = v[::k]
        rows.append(v)
        xs.append(pose_features(v, feature_set))
        labels += [label] * len(v)
        users += [f.user] * len(v)
    if not xs:
        raise OptionError("data", "no frames with a hand in the data")
    return StaticData(np.vstack(xs), np.vstack(rows), labels, users)
