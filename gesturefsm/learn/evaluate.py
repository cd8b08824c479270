"""Running a recognizer over a dataset, frame by frame as live, and scoring it.

One function a kind: :func:`evaluate_deterministic` (the rules, per frame as
live), :func:`evaluate_static` (a learned static model, per frame),
:func:`evaluate_dynamic` (a learned dynamic model, per recording). Each returns a
:class:`ConfusionReport` whose ``extra`` has the same keys where they apply:
``accuracy_top`` (the top class, no abstention), ``ece``, ``abstention_rate``,
``accuracy_judged`` (on what was not abstained) and the time a query or frame
takes. ``split="users"`` scores each user with the same recipe retrained without
them.

Static gestures are scored per frame (frames of a recording whose frames carry
their own labels, like synthetic ones, are scored only where labelled: a pose
is judged once it is held). Dynamic gestures are scored per recording: the first
dynamic gesture that fires, or ``none``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gesturefsm.errors import ConfigError, OptionError
from gesturefsm.hand.dataset import DataFile, LabelMap, map_line, read_file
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
        """True when some frame carries its own label."""
        return any(lab is not None for _, _, _, lab in self.frames)


def map_label(label: str, label_map: dict[str, str], known: set[str], where: str) -> str:
    """``label`` mapped by ``label_map``; a result that is no known gesture nor ``none`` is a
    :class:`ConfigError` at ``where``."""
    out = label_map.get(label, label)
    if out != NONE and out not in known and label in label_map and isinstance(label_map, LabelMap):
        file, line = map_line(label_map, label)
        raise ConfigError(
            f"label {label!r} maps to {out!r}, which is not a gesture of the gesture file "
            f"(gestures: {', '.join(sorted(known))}, or none)",
            file,
            line,
        )
    if out != NONE and out not in known:
        raise ConfigError(
            f"label {label!r} is not a gesture of the gesture file; map it with --labels (to a gesture name or none)",
            where,
        )
    return out


def prepare(files: list[DataFile], label_map: dict[str, str], known: set[str]) -> list[Prepared]:
    """Each readable recording run through the hand pipeline, with its (and its frames') labels mapped."""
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


def frames_of(data, side: str = "right") -> tuple[np.ndarray, np.ndarray]:
    """Processed frames (N, F) of ``side`` in prepared recordings
    (:func:`~gesturefsm.learn.evaluate.prepare`), and each one's label (the frame's own, else
    its recording's)."""
    rows, truth = [], []
    for d in data:
        for _, processed, _, lab in d.frames:
            pf = processed.get(side)
            if pf is not None:
                rows.append(pf.values)
                truth.append(lab if lab is not None else d.truth)
    if not rows:
        return np.zeros((0, 0)), np.array([], dtype=str)
    return np.array(rows), np.array(truth)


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


def static_accuracy_independent(rules: StaticRules, x: np.ndarray, truth: np.ndarray, conf_ok: np.ndarray) -> float:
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


def _judged_report(
    truth: list[str], pred: list[str], top: list[str], probs: np.ndarray, classes: list[str]
) -> ConfusionReport:
    """The confusion report of learned predictions, with the scores every learned kind shares."""
    from gesturefsm.recognize.static.learned import ece

    idx = np.array([classes.index(t) if t in classes else -1 for t in truth])
    report = ConfusionReport.from_pairs(truth, pred, list(classes) + [UNKNOWN])
    judged = [(a, b) for a, b in zip(truth, pred) if b != UNKNOWN]
    report.extra = {
        "accuracy_top": sum(a == b for a, b in zip(truth, top)) / max(len(truth), 1),
        # calibration over every prediction, by the probability of the top class
        "ece": ece(probs, idx) if len(idx) and (idx >= 0).all() else None,
        "abstention_rate": sum(b == UNKNOWN for b in pred) / max(len(pred), 1),
        "accuracy_judged": sum(a == b for a, b in judged) / len(judged) if judged else None,
    }
    return report


def _check_labels(labels, classes, split: str | None, what: str) -> None:
    unknown = sorted(set(labels) - set(classes))
    if unknown and not split:  # retrained folds learn the data's own labels
        raise OptionError(
            "labels", f"labels {', '.join(unknown)} are not {what} of the model; map them with a label map"
        )


def evaluate_static(model, data, split: str | None = None, timing_rows: int = 200) -> ConfusionReport:
    """A learned static model (:mod:`gesturefsm.recognize.static.model`) on ``data`` (its
    StaticData), frame by frame; ``ms_per_frame`` is the whole live path on one frame."""
    import time

    from gesturefsm.recognize.static import model as staticmodel

    _check_labels(data.labels, model.classes, split, "classes")
    truth, pred, top, probs = [], [], [], []
    if split == "users":
        for _, te, m in staticmodel.leave_one_user_out(model, data):
            p, _, _, lab = m.predict_features(m.features_from_pose(data.x[te]))
            truth += [lab_ for lab_, t in zip(data.labels, te) if t]
            pred += list(lab)
            top += [m.classes[j] for j in p.argmax(1)]
            probs.append(p)
    else:
        p, _, _, lab = model.predict_features((data.x - model.mean) / model.std)
        truth, pred, top = list(data.labels), list(lab), [model.classes[j] for j in p.argmax(1)]
        probs.append(p)
    report = _judged_report(truth, pred, top, np.vstack(probs), list(model.classes))
    t0 = time.perf_counter()
    for row in data.rows[:timing_rows]:
        model.predict(row)
    ms = (time.perf_counter() - t0) / max(min(timing_rows, len(data.rows)), 1) * 1e3
    report.extra.update({"ms_per_frame": round(ms, 3), "model": model.kind, "split": split or "none"})
    return report


def evaluate_dynamic(model, data, split: str | None = None) -> ConfusionReport:
    """A learned dynamic model (kNN/ProMP, the landmark net or their ensemble) on ``data`` (its DynamicData), one
    prediction a recording; ``ms_per_query`` is the model's time a recording."""
    from gesturefsm.recognize.dynamic import model as dynamicmodel

    _check_labels(data.labels, model.classes, split, "gestures")
    net = model.opts.method in ("net", "ensemble")  # no templates, no distance of its own
    if split == "users" and model.opts.method == "ensemble":
        from gesturefsm.recognize.dynamic import ensemble

        folds = ensemble.leave_one_user_out(data, model)
    elif split == "users" and net:
        from gesturefsm.recognize.dynamic import net as dynamicnet

        folds = dynamicnet.leave_one_user_out(data, model.opts)
    elif split == "users":
        folds = dynamicmodel.leave_one_user_out(data, model.spec, model.opts)
    else:
        folds = [dynamicmodel.Fold("-", list(range(len(data.tracks))), model, model.predict(data.tracks))]
    truth, pred, top, probs, ms, runs = [], [], [], [], [], []
    for f in folds:
        p = f.prediction
        truth += [data.labels[i] for i in f.test]
        pred += p.labels
        top += [f.model.classes[j] for j in p.probs.argmax(1)]
        probs.append(p.probs)
        ms.append((p.ms_per_query, len(f.test)))
        runs.append(p.dtw_runs)
    report = _judged_report(truth, pred, top, np.vstack(probs), list(model.classes))
    report.extra.update(
        {
            "ms_per_query": round(sum(a * n for a, n in ms) / max(len(truth), 1), 3),
            "method": model.opts.method,
            "split": split or "none",
            "skipped": len(data.skipped),
        }
    )
    if not net:  # what only a template model has: a net (or the ensemble) would report zeros
        report.extra.update(
            {
                "dtw_per_query": round(float(np.mean(runs)), 1),
                "templates": int(len(model.templates)),
                "distance": model.opts.distance,
            }
        )
    return report
