"""The main job: the thesis's three tasks as headless scenarios, and what users see when one is wrong."""

import json
from pathlib import Path

import pytest

from gesturefsm.cli import main
from gesturefsm.runs.study import run_study
from conftest import at

ROOT = Path(__file__).resolve().parents[1]
TASKS = ["pick_place", "drawer", "button"]


# the study's mechanism on a few operators, every one of whom succeeds; the success rate over 20
# seeded operators per task (goal >= 0.95) is bench/scenarios.py's figure
OPERATORS = 4


@pytest.mark.parametrize("task", TASKS)
def test_each_task_succeeds_for_seeded_operators(task):
    out = run_study(ROOT / "examples" / f"{task}.yaml", OPERATORS, workers=2)
    assert out["success_rate"] >= 0.95, [o for o in out["operators"] if not o["success"]]
    assert len(out["operators"]) == OPERATORS and out["sim_s"] > OPERATORS * 5  # real runs, several seconds each


def test_run_command_prints_criteria_and_json(tmp_path, capsys):
    log = tmp_path / "run.jsonl"
    assert main(["run", str(ROOT / "examples" / "button.yaml"), "--log", str(log), "--json"]) == 0
    captured = capsys.readouterr()
    result = json.loads(captured.out)  # with --json, stdout is the JSON object alone
    assert result["success"] is True and set(result) >= {"success", "sim_s", "wall_s", "criteria"}
    assert any(line.startswith("PASS") for line in captured.err.splitlines())  # the human text
    assert all(c["ok"] for c in result["criteria"])
    rows = [json.loads(line) for line in log.read_text().splitlines()]
    assert len(rows) > 300 and {"t", "state", "tool", "q", "events", "target"} <= set(rows[0])


def test_a_scenario_that_cannot_succeed_says_which_criterion_and_why(tmp_path, capsys):
    text = (ROOT / "examples" / "button.yaml").read_text()
    text = text.replace("{clicks: {button: button_2, count: 1}}", "{clicks: {button: button_3, count: 1}}")
    text = text.replace("scene: ../", f"scene: {ROOT}/").replace("behaviour: ../", f"behaviour: {ROOT}/")
    path = tmp_path / "wrong.yaml"
    path.write_text(text)
    assert main(["run", str(path), "--json"]) == 1
    result = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    failed = [c for c in result["criteria"] if not c["ok"]]
    assert failed == [
        {"criterion": "clicks(button=button_3, count=1)", "ok": False, "why": "clicked 0 time(s), wanted 1"}
    ]


@pytest.mark.parametrize(
    "edit, message",
    [
        (
            ("{reach: button_2}", "{reach: button_9}"),
            "wrong.yaml:11: reach 'button_9': not an object or pose of the scene",
        ),
        (("{gesture: pin}", "{gesture: pinn}"), "wrong.yaml:12: unknown gesture 'pinn'"),
        (
            ("{reach: button_2}", "{reach: button_2, tolerence: 0.01}"),
            "wrong.yaml:11: reach step: unknown field 'tolerence'; did you mean 'tolerance'?",
        ),
        (("{within: 45}", "{within: soon}"), "wrong.yaml:20: criterion.within must be a number, got 'soon'"),
        (
            ("{within: 45}", "{withn: 45}"),
            "wrong.yaml:20: criterion: one of box_in_goal, socket_opened, socket_closed, "
            "clicks, no_collision, no_safety_stop, state, within per entry, got withn; "
            "did you mean 'within'?",
        ),
        (  # a key that would break the one line is shown as Python writes it
            ("{within: 45}", '{"with\\nin": 45}'),
            "wrong.yaml:20: criterion: one of box_in_goal, socket_opened, socket_closed, "
            "clicks, no_collision, no_safety_stop, state, within per entry, got 'with\\nin'",
        ),
        (("../scenes/button.yaml", "../scenes/nope.yaml"), "wrong.yaml:5: scenario.scene: no such file"),
        (
            ("skill: default", "skill: wizard"),
            "wrong.yaml:8: scenario.operator.skill must be one of expert, default, novice",
        ),
        (("time_limit: 60", "time_limit: -1"), "wrong.yaml:21: scenario.time_limit must be >= 1.0"),
    ],
)
def test_broken_scenarios_exit_2_with_file_and_line(tmp_path, capsys, edit, message):
    text = (ROOT / "examples" / "button.yaml").read_text().replace(*edit)
    text = text.replace("scene: ../", f"scene: {ROOT}/").replace("behaviour: ../", f"behaviour: {ROOT}/")
    path = tmp_path / "wrong.yaml"
    path.write_text(text)
    assert main(["run", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0
    assert err.startswith(at(tmp_path, message)), err


def test_study_command_reports_the_user_study_table(capsys):
    assert (
        main(
            [
                "study",
                str(ROOT / "examples" / "drawer.yaml"),
                "--operators",
                "3",
                "--skills",
                "novice,default,expert",
                "--json",
            ]
        )
        == 0
    )
    captured = capsys.readouterr()
    result = json.loads(captured.out)
    assert [o["skill"] for o in result["operators"]] == ["novice", "default", "expert"]
    assert "task_s_mean" in result
    assert "success on the first try" in captured.err


def test_study_on_a_local_ray_cluster():
    pytest.importorskip("ray")
    out = run_study(ROOT / "examples" / "button.yaml", 2, ray_address="local")
    assert len(out["operators"]) == 2


def test_a_study_fails_only_below_the_success_asked_for(tmp_path, capsys):
    text = (ROOT / "examples" / "button.yaml").read_text()
    text = text.replace("scene: ../", f"scene: {ROOT}/").replace("behaviour: ../", f"behaviour: {ROOT}/")
    (tmp_path / "rushed.yaml").write_text(text.replace("time_limit: 60", "time_limit: 1"))  # no click in 1 s
    args = ["study", str(tmp_path / "rushed.yaml"), "--operators", "2", "--workers", "1"]
    assert main(args) == 0  # a study reports ...
    capsys.readouterr()
    assert main([*args, "--min-success", "0.5", "--json"]) == 1  # ... and fails below what is asked
    out = json.loads(capsys.readouterr().out)
    assert out["success_rate"] == 0.0 and out["min_success"] == 0.5
    with pytest.raises(SystemExit) as e:
        main([*args, "--min-success", "95"])
    assert e.value.code == 2
    assert capsys.readouterr().err.endswith("argument --min-success: must be from 0 to 1, got 95\n")


def test_a_step_given_up_after_its_patience_is_in_the_runs_log(tmp_path, capsys):
    """Nothing to grab at home: the arm never holds anything, so the person gives up."""
    f = tmp_path / "s.yaml"
    f.write_text(
        "version: 1\nscene: pick_place\nbehaviour: thesis\noperator:\n  skill: expert\n  script:\n"
        "    - {pose: grab, seconds: 0.4, until: held, patience: 1}\n    - {pose: open_hand, seconds: 0.5}\n"
        "criteria:\n  - no_collision\ntime_limit: 20\n"
    )
    log = tmp_path / "run.jsonl"
    assert main(["run", str(f), "--log", str(log)]) == 0
    noted = [
        (row["t"], text) for row in map(json.loads, log.read_text().splitlines()) for text in row.get("operator", [])
    ]
    gave_up = [(t, text) for t, text in noted if "gave up" in text]
    assert [text for _, text in gave_up] == [
        "step 1: gave up after its patience of 1 s: the arm did not answer the grab (until: held)"
    ]
    assert 1.0 < gave_up[0][0] < 3.0
    assert "step 2 done" in [text for _, text in noted]
