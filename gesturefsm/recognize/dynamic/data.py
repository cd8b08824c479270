"""Datasets for dynamic gestures: recordings -> one :class:`Track` per recording, with labels and users.

The gesture window of a recording (thesis: cut by timestamps) is, by ``cut``:
``all`` its frames (guinevere files hold just the gesture), ``labels`` the frames
labelled with the gesture (our synthetic recordings mark them), ``motion`` the segment
the streaming spotter's motion segmenter finds (the one overlapping the labelled
frames most, if any: train this way for spotting), ``auto`` labels when there are
any, else all. The hand is the requested side's, or the side seen most.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gesturefsm.errors import DataError, OptionError
from gesturefsm.hand.dataset import DataFile, read_file
from gesturefsm.hand.pipeline import HandPipeline
from gesturefsm.recognize.dynamic.trajectory import Track

CUTS = ("auto", "all", "labels", "motion")


@dataclass
class DynamicData:
    """A dynamic-gesture dataset: one track a usable recording, with its label, user and file,
    and the files skipped with why."""

    tracks: list[Track]
    labels: list[str]
    users: list[str]
    files: list[str]
    skipped: dict[str, str]  # file -> why it gave no track

    def subset(self, keep) -> "DynamicData":
        """The recordings at indices ``keep``."""
        keep = list(keep)
        return DynamicData(
            [self.tracks[i] for i in keep],
            [self.labels[i] for i in keep],
            [self.users[i] for i in keep],
            [self.files[i] for i in keep],
            {},
        )


def track_of(frames, side: str | None = None, label: str | None = None, cut: str = "auto") -> Track:
    """The :class:`Track` of one recording's frames (``DataError`` when too few have a hand)."""
    if cut not in CUTS:
        raise OptionError("cut", f"must be one of {', '.join(CUTS)}, got {cut!r}")
    labelled = [f.timestamp for f in frames if label is not None and f.label == label]
    if cut == "labels" or (cut == "auto" and labelled):
        frames = [f for f in frames if f.label == label]
    steps = list(HandPipeline().run(frames))
    if side is None:
        seen = [s for st in steps for s in st.processed]
        side = "right" if seen.count("right") >= seen.count("left") else "left"
    t, hands = [], []
    for st in steps:
        pf = st.processed.get(side)
        if pf is not None:
            t.append(pf.t)
            hands.append(pf.hand)
    if cut == "motion":
        from gesturefsm.recognize.dynamic.spotter import motion_window

        w = motion_window(np.array(t), hands, near=(min(labelled), max(labelled)) if labelled else None)
        keep = [i for i, ti in enumerate(t) if w[0] <= ti <= w[1]]
        t, hands = [t[i] for i in keep], [hands[i] for i in keep]
    return Track.from_hands(t, hands)


def load_dynamic(
    files: list[DataFile], label_map: dict[str, str] | None = None, side: str | None = None, cut: str = "auto"
) -> DynamicData:
    """Every recording's track; a map to ``none`` drops a label; files without enough hand frames
    are skipped and named in ``skipped``."""
    label_map = label_map or {}
    out = DynamicData([], [], [], [], {})
    for f in files:
        label = label_map.get(f.label, f.label)
        if label == "none":
            continue
        got = read_file(f)
        if got is None:
            out.skipped[str(f.path)] = "does not read"
            continue
        frames = got[0]
        try:
            tr = track_of(frames, side, f.label, cut)
        except DataError as e:
            out.skipped[str(f.path)] = e.message
            continue
        out.tracks.append(tr)
        out.labels.append(label)
        out.users.append(f.user)
        out.files.append(str(f.path))
    if not out.tracks:
        raise OptionError("data", "no recording with enough hand frames for a trajectory")
    return out


def synthetic_dynamic(
    users: int = 6, reps: int = 3, names: tuple[str, ...] | None = None, cut: str = "motion", seed: int = 0
) -> DynamicData:
    """Recordings of the synthetic hand's dynamic gestures by ``users`` seeded people (in memory)."""
    from gesturefsm.hand.synthetic import DYNAMIC_NAMES, SyntheticHand, Variability

    names = names or DYNAMIC_NAMES
    out = DynamicData([], [], [], [], {})
    for u in range(users):
        for rep in range(reps):
            for g, name in enumerate(names):
                s = seed * 1_000_003 + 1000 * u + 10 * rep + g
                frames = list(SyntheticHand([{"gesture": name}], Variability(seed=s)))
                where = f"synthetic user {u} {name} rep {rep}"
                try:
                    tr = track_of(frames, "right", name, cut)
                except DataError as e:
                    out.skipped[where] = e.message
                    continue
                out.tracks.append(tr)
                out.labels.append(name)
                out.users.append(f"synthetic_{u:02d}")
                out.files.append(where)
    return out
