"""The detector in its own thread, on the real video (shared/data/video/hand.mp4): the same
detections in the same order as run in line, stale images dropped and counted for a live
camera, a detector's error raised where the frames are read, and the model complexity as
an option."""

import os
import threading
import time

import numpy as np
import pytest

from gesturefsm.cli import main

pytest.importorskip("mediapipe", reason="the camera path needs the webcam extra")

import cv2  # noqa: E402  (the webcam extra brings OpenCV)

from gesturefsm.cli import build_parser  # noqa: E402
from gesturefsm.cli.common import open_source  # noqa: E402
from gesturefsm.errors import ConfigError  # noqa: E402
from gesturefsm.hand.detector_thread import DetectorThread, Shot  # noqa: E402
from gesturefsm.hand.mediapipe_hands import open_detector, quiet_stderr  # noqa: E402
from gesturefsm.hand.video import VideoSource, _resize  # noqa: E402


@pytest.fixture(scope="module")
def clip(data_dir, tmp_path_factory):
    """The video's first 60 frames at 640x360."""
    path = tmp_path_factory.mktemp("clip") / "clip.mp4"
    cap = cv2.VideoCapture(str(data_dir / "video" / "hand.mp4"))
    w = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), 30.0, (640, 360))
    for _ in range(60):
        ok, img = cap.read()
        w.write(cv2.resize(img, (640, 360)))
    w.release()
    cap.release()
    return path


def _images(path, n):
    cap = cv2.VideoCapture(str(path))
    out = []
    for _ in range(n):
        ok, img = cap.read()
        out.append(img)
    cap.release()
    return out


def test_a_pipelined_video_gives_the_in_line_detections_in_order(clip):
    with VideoSource(clip) as src:
        piped = list(src)
        counts = src.counts.as_dict()
        captured = [src.capture_time(f.id) for f in piped]
        done = time.perf_counter()
    with VideoSource(clip) as src:  # the detector called in this thread, one image after another
        in_line = [
            src.frame_from_image(_resize(cv2, img, 640), n / src.rate_hz, n) for n, img in enumerate(_images(clip, 60))
        ]
    assert [f.id for f in piped] == list(range(60))
    assert counts == {"captured": 60, "detected": 60, "dropped": 0}
    assert [f.timestamp for f in piped] == [f.timestamp for f in in_line]
    for a, b in zip(piped, in_line):
        assert [(h.id, h.side) for h in a.hands] == [(h.id, h.side) for h in b.hands]
        for ha, hb in zip(a.hands, b.hands):
            assert np.array_equal(ha.joints, hb.joints) and np.array_equal(ha.palm_position, hb.palm_position)
    assert sum(bool(f.hands) for f in piped) >= 58
    assert all(c is not None for c in captured) and captured == sorted(captured) and captured[-1] < done


def test_realtime_reads_no_image_before_its_time_in_the_file(clip):
    with VideoSource(clip, realtime=True) as src:
        frames = []
        for f in src:
            frames.append(f)
            if len(frames) == 15:
                break
        read = [src.capture_time(f.id) for f in frames]
    assert [f.id for f in frames] == list(range(15)) and src.counts.dropped == 0
    assert all(r - read[0] >= f.timestamp - 1e-3 for r, f in zip(read, frames))


def test_a_live_detector_drops_stale_images_keeps_order_and_the_newest(clip):
    """Images coming faster than the detector: the waiting one gives way to the newer."""
    det = open_detector(complexity=0)
    worker = DetectorThread(det, newest_only=True)
    try:
        for n, img in enumerate(_images(clip, 40)):
            rgb = cv2.cvtColor(img, cv2.COLOR_BGR2RGB)
            worker.submit(Shot(n, n / 30, time.perf_counter(), rgb, 640, 360))
        got = []
        while worker.in_flight:
            got.append(worker.get(timeout=30))
    finally:
        worker.close()
        det.close()
    c = worker.counts
    idx = [d.index for d in got]
    assert idx == sorted(set(idx)) and idx[-1] == 39  # in order, none twice, the newest kept
    assert c.captured == 40 and c.dropped > 0 and c.detected == len(got) == 40 - c.dropped
    assert "dropped as stale (the detector was slower than the camera)" in c.text()


def test_a_detector_error_is_raised_where_the_frames_are_read(clip):
    det = open_detector(complexity=0)
    worker = DetectorThread(det)
    try:
        img = cv2.cvtColor(_images(clip, 1)[0], cv2.COLOR_BGR2RGB)
        worker.submit(Shot(0, 0.0, time.perf_counter(), img, 640, 360))
        worker.submit(Shot(1, 1 / 30, time.perf_counter(), np.dstack((img, img[:, :, :1])), 640, 360))  # RGBA
        assert worker.get(timeout=30).landmarks
        with pytest.raises(ValueError, match="three channel"):
            worker.get(timeout=30)
    finally:
        worker.close()
        det.close()


def test_complexity_reaches_the_detector_and_a_bad_one_is_one_line(clip, capsys):
    args = build_parser().parse_args(["replay", "--file", str(clip), "--complexity", "0"])
    with open_source(args) as src:
        assert src.detector.name.endswith("(complexity 0)")
    with pytest.raises(SystemExit) as e:  # argparse's usage errors exit from the parser
        main(["replay", "--file", str(clip), "--complexity", "2"])
    assert e.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["gesturefsm replay: argument --complexity: invalid choice: 2 (choose from 0, 1)"]


def test_a_scenario_complexity_other_than_0_or_1_names_its_line(tmp_path, clip):
    from gesturefsm.scenario.spec import load_scenario

    root = __import__("pathlib").Path(__file__).resolve().parents[1]
    sc = tmp_path / "video.yaml"
    sc.write_text(f"""version: 1
scene: {root / "scenes" / "pick_place.yaml"}
behaviour: {root / "behaviours" / "thesis.yaml"}
operator:
  source:
    kind: video
    file: {clip}
    complexity: 2
criteria: [no_safety_stop]
""")
    with pytest.raises(ConfigError) as e:
        load_scenario(sc)
    assert str(e.value) == f"{sc}:8: operator.source.complexity must be 0 (lite) or 1 (full), got 2"


def test_replay_says_what_the_camera_dropped(clip, capsys):
    import json

    assert main(["replay", "--file", str(clip), "--json"]) == 0
    cap = capsys.readouterr()
    assert json.loads(cap.out)["camera"] == {"captured": 60, "detected": 60, "dropped": 0}
    assert "  camera: 60 images, 60 detected" in cap.err.splitlines()


def test_silencing_stderr_from_two_threads_leaves_it_restored():
    """The decoder and the detector's thread both silence fd 2; overlapping, it comes back."""
    before = os.fstat(2)
    first_in, second_in, first_out = threading.Event(), threading.Event(), threading.Event()

    def first():  # enters first, leaves first
        with quiet_stderr():
            first_in.set()
            second_in.wait(5)
        first_out.set()

    def second():
        first_in.wait(5)
        with quiet_stderr():
            second_in.set()
            first_out.wait(5)

    threads = [threading.Thread(target=first), threading.Thread(target=second)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(10)
    after = os.fstat(2)
    assert (after.st_dev, after.st_ino) == (before.st_dev, before.st_ino)
