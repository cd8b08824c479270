"""Running a recognizer over a dataset, frame by frame as live, and scoring it.

Static gestures are scored per frame (frames of a recording whose frames carry
their own labels, like synthetic ones, are scored only where labelled: a pose
is judged once it is held). Dynamic gestures are scored per recording: the first
dynamic gesture that fires, or ``none``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gesturefsm.errors import ConfigError
from gesturefsm.hand.dataset import DataFile, read_file
from gesturefsm.hand.features import ProcessedFrame
from gesturefsm.hand.buffer import HandMemory
from gesturefsm.hand.pipeline import HandPipeline
from gesturefsm.recognize.rules.deterministic import DeterministicRecognizer, StaticRules
from gesturefsm.recognize.events import NONE, UNKNOWN
from gesturefsm.recognize.rules.gestureset import GestureSet
from gesturefsm.recognize.report import ConfusionReport


@dataclass
class Prepared:
    """One recording after the hand stage: what the recognizers need, computed once."""

    file: DataFile
    truth: str
    frames: list[tuple[float, dict[str, ProcessedFrame], bool, str | None]]

    @property
    def frame_labelled(self) -> bool:
        return any(lab is not None for _, _, _, lab in self.frames)


def map_label(label: str, label_map: dict[str, str], known: set[str], where: str) -> str:
    out = label_map.get(label, label)
    if out != NONE and out not in known:
        raise ConfigError(f"label {label!r} is not a gesture of the gesture file; map it with "
                          f"--labels (to a gesture name or none)", where)
    return out


def prepare(files: list[DataFile], label_map: dict[str, str], known: set[str]) -> list[Prepared]:
    out = []
    for f in files:
        truth = map_label(f.label, label_map, known, str(f.path))
        got = read_file(f)
        if got is None:
            continue
        frames = got[0]
        pipe = HandPipeline()
        rows = []
        for step in pipe.run(frames):
            lab = step.frame.label
            if lab is not None:
                lab = map_label(lab, label_map, known, str(f.path))
            rows.append((step.frame.timestamp, step.processed, step.frame.independent, lab))
        out.append(Prepared(f, truth, rows))
    return out


def evaluate_deterministic(gs: GestureSet, data: list[Prepared], side: str = "right") -> ConfusionReport:
    """Frame-level static scores and recording-level dynamic scores of one gesture set."""
    dynamic = {d.name for d in gs.dynamic}
    truth, pred = [], []
    unknown = hidden = 0
    for rec_data in data:
        rec = DeterministicRecognizer(gs)
        pipe_mem = HandMemory()
        labelled = rec_data.frame_labelled
        first_fired = None
        for t, processed, independent, lab in rec_data.frames:
            pipe_mem.add(processed)
            out = rec.update(t, processed, pipe_mem, independent=independent)
            r = out.get(side)
            if r is not None and r.fired and first_fired is None:
                first_fired = r.fired[0]
            if rec_data.truth in dynamic:
                continue
            want = lab if labelled else rec_data.truth
            if want is None or (labelled and want in dynamic):
                continue
            if side not in processed:
                hidden += 1
                continue
            truth.append(want)
            pred.append(r.top)
            unknown += r.top == UNKNOWN
        if rec_data.truth in dynamic:
            truth.append(rec_data.truth)
            pred.append(first_fired or NONE)
    order = [g.name for g in gs.static] + [d.name for d in gs.dynamic] + [NONE, UNKNOWN]
    report = ConfusionReport.from_pairs(truth, pred, order)
    judged = [(a, b) for a, b in zip(truth, pred) if b != UNKNOWN]
    report.extra = {
        "frames_without_hand": hidden,
        "abstention_rate": unknown / max(len(pred), 1),
        "accuracy_judged": (sum(a == b for a, b in judged) / len(judged)) if judged else None,
        "recordings": len(data),
    }
    return report


def static_accuracy_independent(rules: StaticRules, x: np.ndarray, truth: np.ndarray,
                                conf_ok: np.ndarray) -> float:
    """Accuracy of static rules over independent frames ``x (N, F)`` in one vectorised pass.

    Independent frames have no latch history, so each latch is simply value vs ``on``.
    Used by the tuner, where the same frames are scored for many thresholds.
    """
    u = rules.sign * x[:, rules.idx]
    state = u >= rules.on
    on = ~((rules.need_true[None] & ~state[:, None]).any(2) | (rules.need_false[None] & state[:, None]).any(2))
    first = np.where(on.any(1), on.argmax(1), -1)
    names = np.array(list(rules.names) + [NONE])
    pred = np.where(conf_ok, names[first], UNKNOWN)
    return float((pred == truth).mean())

