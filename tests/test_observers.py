"""Observers named in the pipeline spec: found by name in their registry (an unknown one said
with its suggestion before anything opens), attached by ``build`` and finished when the pipeline
closes, one of a user's own added by registering it, and the example of docs/concepts/pipeline.md
run as written."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from gesturefsm import shipped
from gesturefsm.errors import ConfigError, RegistryError
from gesturefsm.hand.source import SourceSpec
from gesturefsm.machine.drive import drive
from gesturefsm.observers import OBSERVERS, ObservedRun, Observer, ObserverKind, ObserverSpec
from gesturefsm.observers.ticklog import TickLog
from gesturefsm.pipeline import PipelineSpec, build
from gesturefsm.runs.runner import run
from gesturefsm.scenario.spec import load_scenario

ROOT = Path(__file__).resolve().parents[1]


class Counting:
    """An observer as a third party would write one: it counts the ticks and says how many."""

    def __init__(self, run: ObservedRun):
        self.run, self.ticks, self.finished = run, 0, 0

    def __call__(self, tick) -> None:
        self.ticks += 1

    def finish(self) -> str:
        self.finished += 1
        return f"counted {self.ticks} ticks of {self.run.what}"


@pytest.fixture
def counting():
    """The ``count`` observer registered for one test, the ones it opened kept to look at."""
    opened: list[Counting] = []

    def open_counting(spec: ObserverSpec, run: ObservedRun) -> Counting:
        opened.append(Counting(run))
        return opened[-1]

    OBSERVERS.register("count", ObserverKind(open_counting, writes_file=False))
    yield opened
    OBSERVERS.unregister("count")


def test_an_observer_of_ones_own_sees_every_tick_and_is_finished_once_when_the_pipeline_closes(counting):
    pipe = build(PipelineSpec(source=SourceSpec("synthetic", seed=1), observers=[ObserverSpec("count")]))
    try:
        drive(pipe.engine, pipe.frames_until, 1.0, pipe.operator)
    finally:
        pipe.close()
    (seen,) = counting
    assert isinstance(seen, Observer)
    assert seen.ticks == 100 and seen.finished == 1  # 1 s of the 100 Hz loop
    assert seen.run.what == "synthetic hand" and "grab" in seen.run.gestures and seen.run.engine is pipe.engine
    assert pipe.said == ["counted 100 ticks of synthetic hand"]


def test_a_title_names_the_run_to_its_observers(counting):
    spec = PipelineSpec(source=SourceSpec("synthetic"), observers=[ObserverSpec("count")], title="morning session")
    build(spec).close()
    assert counting[0].run.what == "morning session"


def test_an_unknown_observer_is_refused_with_the_closest_name_before_anything_opens(tmp_path):
    spec = PipelineSpec(observers=[ObserverSpec("vidoe", str(tmp_path / "run.gif"))])
    with pytest.raises(RegistryError) as e:
        build(spec)
    from gesturefsm.observers import OBSERVERS

    known = ", ".join(sorted(OBSERVERS))  # gesturefsm's own and any plugin's
    assert str(e.value) == f"unknown observer 'vidoe'; did you mean 'video'? (known: {known})"
    assert list(tmp_path.iterdir()) == []


def test_an_observer_that_writes_a_file_needs_one_named():
    with pytest.raises(ConfigError) as e:
        build(PipelineSpec(observers=[ObserverSpec("log", flag="--log")]))
    assert str(e.value) == "--log: the log observer writes a file: name it"


def test_the_log_observer_writes_a_line_a_tick_with_what_the_operator_noted(tmp_path):
    log = tmp_path / "logs" / "button.jsonl"
    r = run(load_scenario(shipped.scenario("button")), observers=[ObserverSpec("log", str(log))])
    assert r.success and r.wrote == []  # a log is asked for by name: nothing to tell
    rows = [json.loads(line) for line in log.read_text().splitlines()]
    assert len(rows) == round(r.sim_s * 100)
    assert set(rows[0]) == {
        "t",
        "state",
        "tops",
        "status",
        "events",
        "triggers",
        "target",
        "tool",
        "q",
        "safety",
        "notes",
    }
    assert any("operator" in row for row in rows)  # the operator's steps, at the ticks they were done
    assert isinstance(TickLog(str(tmp_path / "other.jsonl")), Observer)


def test_the_pages_example_of_observers_runs_as_written(capsys):
    pytest.importorskip("PIL")
    page = (ROOT / "docs" / "concepts" / "pipeline.md").read_text()
    blocks = re.findall(r"^```python\n(.*?)^```", page, re.S | re.M)
    example = next(b for b in blocks if "ObserverSpec" in b)
    exec(compile(example, "docs/concepts/pipeline.md", "exec"), {})
    said = capsys.readouterr().out.strip().splitlines()[-1]
    assert re.fullmatch(r"200 ticks logged; wrote \S+end\.png", said), said


def test_a_log_that_cannot_be_written_is_one_line_and_exit_2(tmp_path, capsys):
    from gesturefsm.cli import main

    out = tmp_path / "full.jsonl"
    out.symlink_to("/dev/full")  # a disk with no room left
    assert main(["run", "button", "--log", str(out)]) == 2
    assert capsys.readouterr().err.strip().splitlines()[-1] == (
        f"--log: {out}: cannot write the log: No space left on device"
    )
