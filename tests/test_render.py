"""Seeing the robot without a display: a run drawn offscreen into a GIF and a PNG."""

import json
import re
from pathlib import Path

import numpy as np
import pytest

from gesturefsm.cli import main

ROOT = Path(__file__).resolve().parents[1]


def test_a_run_as_a_gif_and_its_last_frame_as_a_png(tmp_path, capsys):
    pytest.importorskip("PIL")
    from PIL import Image

    gif, png = tmp_path / "button.gif", tmp_path / "button.png"
    assert (
        main(
            [
                "run",
                str(ROOT / "examples" / "button.yaml"),
                "--video",
                str(gif),
                "--snapshot",
                str(png),
                "--video-fps",
                "2",
                "--view-size",
                "160x120",
            ]
        )
        == 0
    )
    with Image.open(gif) as im:
        assert im.size == (160, 120) and im.n_frames >= 10  # ~8 s of simulated time at 2 frames/s
    last = np.asarray(Image.open(png).convert("RGB"))
    assert last.shape == (120, 160, 3)
    assert last.std() > 10  # a scene, not a blank image
    wrote = [line for line in capsys.readouterr().err.splitlines() if line.startswith("wrote ")]
    assert len(wrote) == 2 and re.fullmatch(rf"wrote {re.escape(str(gif))} \(\d+ frames\)", wrote[0])
    assert wrote[1] == f"wrote {png}"  # the video's line, then the picture's


def test_an_unknown_picture_format_is_one_line(tmp_path, capsys):
    assert main(["run", str(ROOT / "examples" / "button.yaml"), "--video", str(tmp_path / "x.avi")]) == 2
    assert capsys.readouterr().err.strip().splitlines() == [
        f"--video: {tmp_path / 'x.avi'}: write .gif or .mp4 (a video) or .png (one image)"
    ]


def test_a_study_leaves_a_picture_of_each_runs_end(tmp_path, capsys):
    assert main(["study", "button", "--operators", "2", "--workers", "1", "--snapshots", str(tmp_path), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    names = sorted(p.name for p in tmp_path.glob("*.png"))
    assert names == [Path(r["snapshot"]).name for r in out["operators"]]
    assert names == [f"{r['operator']:03d}-{'pass' if r['success'] else 'fail'}.png" for r in out["operators"]]
