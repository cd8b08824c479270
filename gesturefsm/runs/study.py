"""A simulated user study (thesis 7.3, tables 7.3-7.5): many seeded operators, one scenario.

Runs are independent, so they run in parallel: local worker processes by default,
or a Ray cluster (``--ray ADDRESS``; ``local`` starts a one-machine cluster) for
sweeps larger than one machine. Results are the same either way: each run is seeded.

With real hands (``hands=DIR``) every person in DIR is a row of its own: N seeded
operators perform the task with that person's recorded poses (``per_hands``).
Each run also counts the actions nobody asked for (``wrong_actions``): attaches,
clicks and mode switches beyond what the script's steps call for, read from the
machine's states tick by tick.
"""

from __future__ import annotations

import os
from pathlib import Path
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from gesturefsm.errors import ConfigError, DeviceError, OptionError
from gesturefsm.observers import ObserverSpec

# the pose each dynamic gesture is made with: seeing it is no wrong detection
GESTURE_POSE = {
    "pin": "point",
    "touch": "point",
    "circle_cw": "point",
    "circle_ccw": "point",
    **{f"swipe_{d}": "open_hand" for d in ("left", "right", "up", "down", "forward", "back")},
}


def _quiet_worker() -> None:
    """Workers report through return values (errors included); what they would print
    (pybullet's banner) goes nowhere."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)
    os.dup2(devnull, 2)


class ActionCount:
    """Counts, from a run's ticks, the actions the machine took: entries into states that
    attach or click, and switches of the top-level state (modes)."""

    def __init__(self, behaviour):
        self.attach_states = {
            n for n, s in behaviour.all_states.items() if any(c.unit.name == "attach" for c in s.on_enter)
        }
        self.click_states = {
            n for n, s in behaviour.all_states.items() if any(c.unit.name == "click" for c in s.on_enter)
        }
        self.last: set[str] | None = None
        self.attaches = self.clicks = self.mode_switches = 0
        self.log: list[tuple[float, str]] = []

    def __call__(self, tick) -> None:
        now = set(tick.state.split(","))
        if self.last is not None and now != self.last:
            for st in now - self.last:
                if st in self.attach_states:
                    self.attaches += 1
                    self.log.append((round(tick.t, 2), f"attach ({st})"))
                if st in self.click_states:
                    self.clicks += 1
                    self.log.append((round(tick.t, 2), f"click ({st})"))
            if {s.split("/")[0] for s in now} != {s.split("/")[0] for s in self.last}:
                self.mode_switches += 1
                self.log.append((round(tick.t, 2), f"mode {tick.state}"))
        self.last = now


def asked_for(script: list[dict]) -> dict[str, int]:
    """The actions a script's steps call for: a grab may attach, a pin or touch click,
    a held point switch modes."""
    return {
        "attaches": sum(s.get("pose") == "grab" for s in script),
        "clicks": sum(s.get("gesture") in ("pin", "touch") for s in script),
        "mode_switches": sum(s.get("hold") == "point" for s in script),
    }


def _one(args: tuple) -> dict:
    path, seed, skill, hands, model, snapshots, gestures, rerun, arm, lerobot = (tuple(args) + (None,) * 7)[:10]
    from gesturefsm.runs.runner import run
    from gesturefsm.scenario.spec import load_scenario

    sc = load_scenario(path, arm)
    if hands is not None:  # this row's person: their recorded poses
        sc.operator = {**sc.operator, **hands}
    if model is not None:
        sc.model = model
    if gestures is not None:
        sc.use_gestures(gestures)
    script = sc.operator.get("script", [])
    count = ActionCount(sc.behaviour)
    who = f"{hands['hands_user']}-" if hands else ""
    # each named for its outcome once it is known: written as NAME.ext, then renamed NAME-pass.ext
    observers = []
    if snapshots:
        observers.append(ObserverSpec("snapshot", str(Path(snapshots) / f"{who}{seed:03d}.png")))
    if rerun:
        name = f"{who}{seed:03d} {skill}"
        observers.append(ObserverSpec("rerun", str(Path(rerun) / f"{who}{seed:03d}.rrd"), {"name": name}))
    if lerobot:  # a dataset of this run's own: the study appends them all in order at its end
        from gesturefsm.observers.lerobot_dataset import PARTS

        part = Path(lerobot) / PARTS / f"{who}{seed:03d}"
        observers.append(ObserverSpec("lerobot", str(part), {"task": sc.description or Path(path).stem}))
    r = run(sc, seed=seed, skill=skill, observers=observers, observe=lambda engine: count)
    outcome = "pass" if r.success else "fail"
    written = {}
    for spec in observers:
        path = Path(spec.file)
        if spec.name != "lerobot" and path.exists():
            written[spec.name] = str(path.replace(path.with_name(f"{path.stem}-{outcome}{path.suffix}")))
    expected = {"open_hand"}  # the hand starts open
    for step in script:
        name = step.get("pose") or step.get("hold") or step.get("gesture")
        expected |= {name, GESTURE_POSE.get(name)}
    wrong = {g: n for g, n in r.gestures.items() if g not in expected}
    asked = asked_for(script)
    done = {"attaches": count.attaches, "clicks": count.clicks, "mode_switches": count.mode_switches}
    unasked = {k: max(0, done[k] - asked[k]) for k in done}
    from gesturefsm.scenario.operator import bank_for, poses_needed

    bank = bank_for(sc.operator) if "script" in sc.operator else None
    synthetic = sorted(p for p in poses_needed(script) if bank is None or not bank.has(p))
    return {
        "operator": seed,
        "skill": skill,
        "hands": bank.name if bank else None,
        "synthetic_poses": synthetic if bank else None,
        "success": r.success,
        "task_s": r.task_s,
        "sim_s": round(r.sim_s, 2),
        "wall_s": round(r.wall_s, 3),
        "gestures": r.gestures,
        "gesture_file": os.path.normpath(sc.behaviour.gestures.path),
        "wrong_detections": sum(wrong.values()),
        "actions": done,
        "wrong_actions": sum(unasked.values()),
        "wrong_action_kinds": {k: v for k, v in unasked.items() if v},
        "action_log": count.log,
        "failed": [o.criterion for o in r.criteria if not o.ok] + [o.criterion for o in r.failed_by],
        **written,
    }


def _check_unseen(model_dir: str, user: str, hands_root: str) -> None:
    """A learned model is tried on people it never saw: refuse one trained on this person."""
    from gesturefsm import jsonio
    from gesturefsm.recognize import modelcard

    try:  # a regular file within its limit (a FIFO would hang a plain read)
        card = jsonio.read_json(Path(model_dir) / modelcard.CARD, ConfigError, modelcard.MAX_CARD_BYTES)
    except ConfigError:
        return  # loading the model will say what is wrong with it
    training = card.get("training") if isinstance(card, dict) else None
    if not isinstance(training, dict):
        return
    data = Path(str(training.get("data", "")))
    users = training.get("users")
    if isinstance(users, list) and user in users and data.name in (Path(hands_root).name, Path(hands_root).parent.name):
        raise ConfigError(
            f"the model was trained on {user} of {data}: a study tests people it never saw "
            f"(train it with --exclude-users {user})",
            str(model_dir),
        )


def run_study(
    path: str,
    operators: int,
    workers: int = 0,
    ray_address: str | None = None,
    skills: list[str] = ("default",),
    seed0: int = 0,
    hands: str | None = None,
    hands_labels: str | None = None,
    hands_users: list[str] | None = None,
    model: str | None = None,
    models: dict[str, str] | None = None,
    progress=None,
    snapshots: str | None = None,
    gestures: str | dict[str, str] | None = None,
    rerun: str | None = None,
    arm: str | None = None,
    lerobot: str | None = None,
) -> dict:
    """Run ``operators`` seeded operators of ``path``; with ``hands`` (a folder of recorded hands,
    read through the label map ``hands_labels``), that many for every person in it (or in
    ``hands_users``), each a row of ``per_hands``. ``model`` replaces the scenario's recognizer
    with a trained static model; ``models`` gives one per person (trained without them).
    ``progress(done, total)`` is called as runs finish. ``snapshots``: a folder where each run
    leaves a picture of its scene at the end (``<person>-<seed>-pass|fail.png``); ``rerun``: a folder
    where each run leaves its Rerun recording (``<person>-<seed>-pass|fail.rrd``). ``gestures``: a
    gesture file in place of the behaviour's, or one per person (e.g. calibrated to them). ``arm``:
    a shipped arm's name or an arm file, in place of the scenario's. ``lerobot``: a LeRobot dataset
    every run is appended to as an episode, in the order of the operators (each worker writes a
    dataset of its own; only this process appends them, so no two writers share a file)."""
    from gesturefsm.scenario.spec import load_scenario

    people = [None]
    if hands is None and (hands_users or models or hands_labels):
        given = "hands_users" if hands_users else "models" if models else "hands_labels"
        raise OptionError(given, "needs hands (a folder of recorded hands)")
    op = load_scenario(path, arm).operator  # a bad file or arm fails here, before any worker starts
    if hands is None:
        if op.get("hands"):
            hands, hands_labels = op["hands"], op.get("hands_labels")
    if hands is not None:
        from gesturefsm.hand.handbank import load_banks

        banks = load_banks(hands, hands_labels)
        names = [b.name for b in banks]
        for u in hands_users or ():
            if u not in names:
                raise OptionError("hands_users", f"no person {u!r} in the hands {hands} (people: {', '.join(names)})")
        people = [u for u in names if not hands_users or u in hands_users]
        script = op.get("script")
        if script is None:
            raise OptionError("hands", "real hands perform a script: this scenario's operator has none")
        from gesturefsm.scenario.operator import check_bank_covers

        for b in banks:
            if b.name in people:
                check_bank_covers(b, script, str(hands))
    jobs = []
    for user in people:
        cfg = None if user is None else {"hands": str(hands), "hands_labels": hands_labels, "hands_user": user}
        m = (models or {}).get(user, model) if user is not None else model
        if models is not None and user is not None and user not in models:
            raise ConfigError(f"no model for {user} (models are given for {', '.join(models)})", "models")
        if m is not None and user is not None:
            _check_unseen(m, user, hands)
        g = gestures.get(user) if isinstance(gestures, dict) else gestures
        if isinstance(gestures, dict) and g is None:
            raise ConfigError(f"no gesture file for {user} (given for {', '.join(gestures)})", "gestures")
        jobs += [
            (str(path), seed0 + i, skills[i % len(skills)], cfg, m, snapshots, g, rerun, arm, lerobot)
            for i in range(operators)
        ]
    operators = len(jobs)
    rows: list[dict] = []
    if progress is not None:
        progress(0, operators)

    def finished(results) -> None:
        for row in results:  # in job order, as each is ready
            rows.append(row)
            if progress is not None:
                progress(len(rows), operators)

    if ray_address:
        finished(_ray(jobs, ray_address))
    else:
        workers = workers or os.cpu_count() or 1
        if workers == 1 or operators == 1:
            finished(_one(j) for j in jobs)
        else:
            with ProcessPoolExecutor(max_workers=min(workers, operators), initializer=_quiet_worker) as pool:
                finished(pool.map(_one, jobs))
    if lerobot:
        episodes = _gather_episodes(Path(lerobot), jobs)
    ok = [r for r in rows if r["success"]]
    times = [r["task_s"] for r in ok]
    counts: dict[str, int] = {}
    for r in rows:
        for g, n in r["gestures"].items():
            counts[g] = counts.get(g, 0) + n
    out = {
        "scenario": str(path),
        "operators": rows,
        **({"lerobot_episodes": episodes, "lerobot": str(lerobot)} if lerobot else {}),
        "success_rate": len(ok) / max(len(rows), 1),
        "task_s_mean": float(np.mean(times)) if times else None,
        "task_s_median": float(np.median(times)) if times else None,
        "gestures": counts,
        "gesture_files": sorted({r["gesture_file"] for r in rows}),
        "wrong_detections": sum(r["wrong_detections"] for r in rows),
        "wrong_actions": sum(r["wrong_actions"] for r in rows),
        "sim_s": round(sum(r["sim_s"] for r in rows), 2),
        "wall_s": round(sum(r["wall_s"] for r in rows), 2),
    }
    if hands is not None:
        out["hands"] = str(hands)
        out["per_hands"] = per_hands(rows)
    return out


def _gather_episodes(root: Path, jobs: list) -> int:
    """Append each run's own dataset to ``root`` in job order, then remove them; how many episodes."""
    import shutil

    from gesturefsm.observers.lerobot_dataset import PARTS, append_dataset

    added = 0
    for job in jobs:
        hands, seed = job[3], job[1]
        who = f"{hands['hands_user']}-" if hands else ""
        part = root / PARTS / f"{who}{seed:03d}"
        if (part / "meta" / "info.json").is_file():
            added += append_dataset(part, root)
        shutil.rmtree(part, ignore_errors=True)
    shutil.rmtree(root / PARTS, ignore_errors=True)
    return added


def per_hands(rows: list[dict]) -> dict[str, dict]:
    """One entry per person whose recorded hands the operators used."""
    out: dict[str, dict] = {}
    for name in dict.fromkeys(r["hands"] for r in rows):
        mine = [r for r in rows if r["hands"] == name]
        ok = [r for r in mine if r["success"]]
        out[name] = {
            "runs": len(mine),
            "success_rate": len(ok) / len(mine),
            "task_s_mean": round(float(np.mean([r["task_s"] for r in ok])), 2) if ok else None,
            "wrong_actions": sum(r["wrong_actions"] for r in mine),
            "wrong_detections": sum(r["wrong_detections"] for r in mine),
            "synthetic_poses": mine[0]["synthetic_poses"],
            "gesture_file": mine[0]["gesture_file"],
            "failed": sorted({c for r in mine for c in r["failed"]}),
        }
    return out


def _ray(jobs: list, address: str) -> list:
    try:
        import ray
    except ImportError:
        from gesturefsm.install import extra

        raise DeviceError(f"--ray needs Ray: {extra('cluster')}") from None
    started = not ray.is_initialized()
    if address == "local":  # a one-machine Ray cluster (Ray >= 2.54 has no "local mode" any more)
        ray.init(include_dashboard=False, log_to_driver=False, ignore_reinit_error=True)
    else:
        ray.init(address=address, ignore_reinit_error=True, log_to_driver=False)
    try:
        remote = ray.remote(_one)
        return [ray.get(ref) for ref in [remote.remote(j) for j in jobs]]  # one at a time: progress as they come
    finally:
        if started:
            ray.shutdown()


def study_text(out: dict) -> str:
    """The study as a table: one row per operator, then the success rate, mean task time (s) and
    wrong detections (the real-hands table when the study had hands)."""
    if "per_hands" in out:
        return hands_text(out)
    lines = [
        f"study of {out['scenario']}: {len(out['operators'])} operators",
        f"{'operator':>8} {'skill':>8} {'success':>8} {'time s':>7} {'wrong':>6}  gestures detected",
    ]
    for r in out["operators"]:
        t = f"{r['task_s']:.1f}" if r["task_s"] is not None else "-"
        g = ", ".join(f"{k} {v}" for k, v in sorted(r["gestures"].items()))
        lines.append(
            f"{r['operator']:>8} {r['skill']:>8} {'yes' if r['success'] else 'NO':>8} {t:>7} "
            f"{r['wrong_detections']:>6}  {g}"
        )
    mean = f"{out['task_s_mean']:.1f} s" if out["task_s_mean"] is not None else "-"
    lines.append(
        f"success on the first try: {out['success_rate']:.0%}; mean task time {mean}; "
        f"wrong detections {out['wrong_detections']}"
    )
    return "\n".join(lines)


def hands_text(out: dict) -> str:
    """The study table with real hands: one row per person."""
    lines = [
        f"study of {out['scenario']} with the recorded hands of {out['hands']}: {len(out['operators'])} runs",
        f"{'hands':>10} {'runs':>5} {'success':>8} {'time s':>7} {'wrong actions':>14}  poses shown synthetic",
    ]
    for name, h in out["per_hands"].items():
        t = f"{h['task_s_mean']:.1f}" if h["task_s_mean"] is not None else "-"
        syn = ", ".join(h["synthetic_poses"]) or "none: every pose is recorded"
        lines.append(f"{name:>10} {h['runs']:>5} {h['success_rate']:>8.0%} {t:>7} {h['wrong_actions']:>14}  {syn}")
    mean = f"{out['task_s_mean']:.1f} s" if out["task_s_mean"] is not None else "-"
    lines.append(
        f"success on the first try: {out['success_rate']:.0%}; mean task time {mean}; "
        f"wrong actions {out['wrong_actions']}; wrong detections {out['wrong_detections']}"
    )
    return "\n".join(lines)
