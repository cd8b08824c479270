"""A real hand on video (shared/data/video/hand.mp4) through MediaPipe, the camera geometry,
the features and the shipped rules, as `gesturefsm recognize --source video` runs it.

The frame ranges below were read off the video by eye (every 10th frame), not off our
output: open hand, each finger bending, the thumb touching each fingertip, two fists."""

import json
import shutil
import threading
import time

import numpy as np
import pytest

from gesturefsm.cli import main
from gesturefsm.errors import DataError
from gesturefsm.hand.features import FEATURE_INDEX

mediapipe = pytest.importorskip("mediapipe", reason="the camera path needs the webcam extra")

from gesturefsm.hand.pipeline import HandPipeline  # noqa: E402
from gesturefsm.hand.video import VideoSource, WebcamSource  # noqa: E402
from gesturefsm.recognize.rules.deterministic import DeterministicRecognizer  # noqa: E402
from gesturefsm.recognize.rules.gestureset import load_gestures  # noqa: E402
from gesturefsm.recognize.trace import trace  # noqa: E402

OPEN = [
    (0, 10),
    (40, 50),
    (82, 100),
    (132, 150),
    (190, 200),
    (232, 242),
    (290, 302),
    (340, 350),
    (390, 400),
    (432, 442),
    (480, 492),
    (532, 542),
    (582, 600),
]
FISTS = [(262, 278), (610, 620)]
THUMB_ON_INDEX = [(312, 330)]  # the other three fingers straight
FINGERS = ("thumb", "index", "middle", "ring", "pinky")
OC = [FEATURE_INDEX[f"oc.{f}"] for f in FINGERS]


def _frames(ranges):
    return [i for a, b in ranges for i in range(a, b + 1)]


@pytest.fixture(scope="module")
def video(data_dir):
    """Every frame of the video through the whole hand stage and the rules, once."""
    src = VideoSource(data_dir / "video" / "hand.mp4")
    pipe = HandPipeline(filter_factory=src.default_filter.factory())
    gs = load_gestures()
    oc, rows = {}, []
    with src:
        for tr in trace(src, DeterministicRecognizer(gs), pipe):
            rows.append(tr)
            if tr.hand:
                oc[tr.frame] = pipe.memory["right"].latest()[OC]
    return {"rows": rows, "oc": oc, "gestures": gs}


def test_a_hand_is_found_in_nearly_every_frame(video):
    rows = video["rows"]
    assert len(rows) == 621
    assert sum(r.hand for r in rows) >= 0.98 * len(rows)


def test_open_hand_stretches_have_five_open_fingers_and_select_open_hand(video):
    frames = _frames(OPEN)
    open_thresholds = np.array([0.94, 0.8, 0.8, 0.8, 0.8])  # gestures/thesis.yaml: open latches, on
    five_open = [bool((video["oc"][i] >= open_thresholds).all()) for i in frames if i in video["oc"]]
    assert np.mean(five_open) >= 0.85
    selected = [video["rows"][i].selected for i in frames]
    assert selected.count("open_hand") >= 0.9 * len(frames)


def test_fists_give_grab(video):
    frames = _frames(FISTS)
    assert [video["rows"][i].selected for i in frames].count("grab") >= 0.9 * len(frames)


def test_the_thumb_touching_the_index_gives_pinch(video):
    frames = _frames(THUMB_ON_INDEX)
    assert [video["rows"][i].selected for i in frames].count("pinch") >= 0.75 * len(frames)


def test_recognize_writes_a_line_per_frame_and_a_summary(tmp_path, capsys, data_dir):
    out = tmp_path / "hand.jsonl"
    # the first 60 frames of the video are enough to show the shape of the output
    clip = tmp_path / "clip.mp4"
    _cut(data_dir / "video" / "hand.mp4", clip, 60)
    assert main(["recognize", "--source", "video", "--file", str(clip), "--jsonl", str(out), "--json"]) == 0
    lines = [json.loads(x) for x in out.read_text().splitlines()]
    assert len(lines) == 60
    assert set(lines[0]) == {"frame", "t", "hand", "selected", "on", "events"}
    assert lines[0]["selected"] == "open_hand" and lines[0]["events"][0]["kind"] == "onset"
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert summary["frames"] == 60 and sum(summary["selected"].values()) == 60


def _cut(src, dest, frames: int) -> None:
    import cv2

    cap = cv2.VideoCapture(str(src))
    w = cv2.VideoWriter(str(dest), cv2.VideoWriter_fourcc(*"mp4v"), 30.0, (640, 360))
    for _ in range(frames):
        ok, img = cap.read()
        w.write(cv2.resize(img, (640, 360)))
    w.release()
    cap.release()


def test_a_truncated_video_is_one_line_naming_the_file(tmp_path, capsys, data_dir):
    half = tmp_path / "half.mp4"
    data = (data_dir / "video" / "hand.mp4").read_bytes()
    half.write_bytes(data[: len(data) // 2])  # its index (moov) is at the end: nothing decodes
    assert main(["replay", "--source", "video", "--file", str(half)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"{half}: cannot read this as a video (truncated, corrupt, or not a video file)"]


def test_a_video_corrupt_in_the_middle_keeps_what_decoded_and_says_so(tmp_path, data_dir):
    bad = tmp_path / "corrupt.mp4"
    data = bytearray((data_dir / "video" / "hand.mp4").read_bytes())
    data[40_000:400_000] = bytes(360_000)  # from about the 40th frame on
    bad.write_bytes(bytes(data))
    src = VideoSource(bad)
    got = []
    with pytest.raises(
        DataError,
        match=r"corrupt.mp4: the video ended after \d+ of its 621 frames "
        r"\(truncated or corrupt\)",
    ):
        for f in src:
            got.append(f)
    assert 10 < len(got) < 621 and all(f.hands for f in got[:10])


def test_the_tasks_api_with_a_task_file_finds_the_same_right_hand(tmp_path, data_dir):
    """Wheels after 0.10.21 need --mp-model: a task file made of this wheel's own models runs it."""
    from gesturefsm.hand.mediapipe_hands import bundled_task_file

    task = bundled_task_file(tmp_path / "hand_landmarker.task")
    clip = tmp_path / "clip.mp4"
    _cut(data_dir / "video" / "hand.mp4", clip, 30)
    src = VideoSource(clip, model=str(task))
    frames = list(src)
    assert "tasks" in src.detector.name
    assert sum(bool(f.hands) for f in frames) >= 28
    assert {h.side for f in frames for h in f.hands} == {"right"}


def test_mediapipe_without_the_legacy_model_asks_for_a_task_file(monkeypatch, capsys, data_dir):
    monkeypatch.delattr(mediapipe, "solutions")
    assert main(["replay", "--source", "video", "--file", str(data_dir / "video" / "hand.mp4")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "pass --mp-model hand_landmarker.task" in err[0]


def test_no_mediapipe_is_one_line_naming_the_install(monkeypatch, capsys, data_dir):
    import sys

    monkeypatch.setitem(sys.modules, "mediapipe", None)  # what an install without the extra sees
    assert main(["replay", "--source", "video", "--file", str(data_dir / "video" / "hand.mp4")]) == 2
    assert capsys.readouterr().err.strip().splitlines() == ["camera sources need MediaPipe: pip install -e '.[webcam]'"]


def test_no_camera_is_one_line_and_exit_2(capsys):
    assert main(["replay", "--source", "webcam:57"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [
        "no camera at index 57 (OpenCV could not open it); try another --source webcam:INDEX, "
        "or --source video --file FILE"
    ]


class _Unplugged:
    """A camera whose cable is pulled after ``good`` frames and plugged back ``gap`` reads later.

    Its frames are the real video's, decoded by OpenCV and delivered at 30 frames/s as a
    camera does (a read waits for the next frame): only the outage is staged."""

    def __init__(self, path, good, gap, log):
        import cv2

        self.cap = cv2.VideoCapture(str(path))
        self.good, self.gap, self.log, self.reads = good, gap, log, 0
        self.due = time.perf_counter()

    def isOpened(self):
        return True

    def set(self, *a):
        return True

    def read(self):
        self.due += 1 / 30
        time.sleep(max(0.0, self.due - time.perf_counter()))
        self.reads += 1
        if self.good < self.reads <= self.good + self.gap:
            return False, None
        return self.cap.read()

    def release(self):
        self.log.append("released")


def test_a_camera_that_stops_is_reported_and_the_source_resumes(data_dir):
    log = []
    cams = []

    def factory(index):
        if not cams:
            cams.append(_Unplugged(data_dir / "video" / "hand.mp4", good=15, gap=10**9, log=log))
        else:  # reconnecting opens a working camera again
            cams.append(_Unplugged(data_dir / "video" / "hand.mp4", good=10**9, gap=0, log=log))
        return cams[-1]

    src = WebcamSource(0, timeout_s=0.2, reconnect=True, capture_factory=factory)
    problems = []
    done = threading.Event()

    def watch():  # what the dashboard shows while the source yields nothing
        while not done.is_set():
            if src.problem and not problems:
                problems.append(src.problem)
            time.sleep(0.002)

    w = threading.Thread(target=watch, daemon=True)
    w.start()
    frames = []
    for f in src:  # blocks through the outage, then resumes on the new camera
        frames.append(f)
        if f.id >= 15:  # the first 15 images were the first camera's
            break
    done.set()
    w.join(timeout=5)
    before, after = frames[:-1], frames[-1]
    assert before and all(f.hands for f in before) and after.hands
    assert problems and problems[0].startswith("camera 0 delivered no frame for ")
    assert problems[0].endswith("the arm holds; reconnecting")
    assert src.problem is None and "released" in log
    assert after.timestamp > before[-1].timestamp + 0.2
    ids = [f.id for f in frames]
    assert ids == sorted(set(ids))  # in capture order, none twice
    src.close()


def test_the_dashboard_without_a_camera_shows_a_message(tmp_path):
    from gesturefsm.ui.dashboard import build

    loop, what, problem = build("webcam:57")
    assert loop is None and what == "webcam 57"
    assert problem.startswith("cannot start: no camera at index 57")


def test_recording_a_video_writes_our_native_format(tmp_path, data_dir):
    clip = tmp_path / "clip.mp4"
    _cut(data_dir / "video" / "hand.mp4", clip, 20)
    assert (
        main(
            [
                "record",
                "--source",
                "video",
                "--file",
                str(clip),
                "--label",
                "wave",
                "--out",
                str(tmp_path / "data"),
                "--user",
                "me",
            ]
        )
        == 0
    )
    assert (
        main(["record", "--file", str(clip), "--label", "wave", "--out", str(tmp_path / "data"), "--user", "me"]) == 0
    )  # a second take is rep 2, never over the first
    from gesturefsm.hand.recording import load_recording

    frames, header = load_recording(tmp_path / "data" / "me" / "wave-2.npz")
    assert len(frames) == 20 and header["source"] == "VideoSource"
    assert header["camera"]["placement"] == "desk" and frames[0].hands[0].side == "right"
    assert (tmp_path / "data" / "me" / "wave-1.npz").exists()
    shutil.rmtree(tmp_path / "data")


def test_a_scenario_can_take_its_hand_from_a_video(tmp_path, data_dir):
    """The pick/place scene driven by the video's hand: it runs, the hand reaches the machine."""
    from gesturefsm.runs.runner import run
    from gesturefsm.scenario.spec import load_scenario

    root = __import__("pathlib").Path(__file__).resolve().parents[1]
    clip = tmp_path / "clip.mp4"
    _cut(data_dir / "video" / "hand.mp4", clip, 90)
    sc = tmp_path / "video.yaml"
    sc.write_text(f"""version: 1
scene: {root / "scenes" / "pick_place.yaml"}
behaviour: {root / "behaviours" / "thesis.yaml"}
operator:
  source: {{kind: video, file: {clip}, placement: desk}}
criteria:
  - no_safety_stop
time_limit: 10
""")
    r = run(load_scenario(sc))
    assert r.success and r.stopped == "script done"
    assert r.gestures.get("open_hand", 0) >= 1
