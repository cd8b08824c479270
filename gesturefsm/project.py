"""A project folder of one's own (``gesturefsm init DIR``): editable copies of a shipped example.

The folder holds the example's scenario, its behaviour, the behaviour's gesture file and the
scene, each a copy with its comments, and references rewritten to point at the copies beside
it, so the folder checks and runs as it is from any install (a wheel has no clone to lean on).
A trained model the example names stays the shipped one, by name: a model is data, not
something to edit by hand.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

from gesturefsm import shipped
from gesturefsm.errors import ConfigError

SCENE, BEHAVIOUR, GESTURES = "scene.yaml", "behaviour.yaml", "gestures.yaml"

README = """# {name}: a gesturefsm project of your own

Started from the shipped example `{example}` by `gesturefsm init`. Every file here is yours to edit:

- `{scenario}`: the scenario: which scene and behaviour, what the simulated operator does
  (`operator.script`), and what must hold for the run to pass (`criteria`).
- `{behaviour}`: the behaviour: states, and the transitions gestures fire between them.
- `{gestures}`: the gestures the recognizer knows, and the thresholds of each.
- `{scene}`: the scene: the table, its boxes, drawers and buttons, named poses.

Check every file, then run the scenario (exit 0 when every criterion holds):

    gesturefsm check {dir}
    gesturefsm run {dir}/{scenario}

A field may name a shipped file instead of a copy (`scene: drawer`, `behaviour: thesis`,
`gestures: thesis`); a file of your own of that name comes first.
"""


@dataclass
class Project:
    """A project folder written by :func:`init`: its folder, the scenario in it, and every file written."""

    folder: Path
    scenario: Path
    example: str
    files: list[Path] = field(default_factory=list)
    replaced: dict[Path, Path] = field(default_factory=dict)  # a file --force replaced -> its backup


def _set_field(text: str, key: str, value: str, file: str) -> str:
    """``text`` with the top-level ``key: ...`` line's value replaced (a comment after it kept)."""
    pattern = re.compile(rf"^{key}:[ \t]*[^#\n]*?([ \t]*#.*)?$", re.MULTILINE)
    if not pattern.search(text):
        raise ConfigError(f"no top-level {key}: line to point at the copy", file)
    return pattern.sub(lambda m: f"{key}: {value}{m.group(1) or ''}", text, count=1)


def _model_name(path: str | None) -> str | None:
    """A shipped model by its name (it stays shipped); a model elsewhere by its absolute path."""
    if path is None:
        return None
    p = Path(path)
    return p.name if p.parent == shipped.folder() / "models" else str(p.resolve())


def init(folder: str | Path, example: str = "pick_place", force: bool = False) -> Project:
    """Write a project folder started from the shipped example ``example`` (a name ``gesturefsm
    examples`` lists) and return what was written. A folder that holds anything is refused unless
    ``force``, which replaces the files of these names and leaves every other file alone."""
    from gesturefsm.scenario.spec import load_scenario

    out = Path(folder)
    if out.exists() and not out.is_dir():
        raise ConfigError("is a file; a project is a folder", str(out))
    if out.is_dir() and any(out.iterdir()) and not force:
        raise ConfigError("is not empty; give an empty or new folder, or --force to write into it", str(out))
    if example not in {e.name for e in shipped.examples()}:
        shipped.scenario(example)  # says which names there are
        raise ConfigError("is not a shipped example (gesturefsm examples lists them)", example)
    source = shipped.folder() / "examples" / f"{example}.yaml"
    sc = load_scenario(source)  # the example's files as it reads them
    behaviour_text = Path(sc.behaviour.path).read_text()
    behaviour_text = _set_field(behaviour_text, "gestures", GESTURES, sc.behaviour.path)
    behaviour_text = _set_field(behaviour_text, "scene", SCENE, sc.behaviour.path)
    scenario_text = source.read_text()
    scenario_text = _set_field(scenario_text, "scene", SCENE, str(source))
    scenario_text = _set_field(scenario_text, "behaviour", BEHAVIOUR, str(source))
    models = {"model": _model_name(sc.model), "dynamic": _model_name(sc.dynamic_model)}
    if any(models.values()):
        inline = ", ".join(f"{k}: {v}" for k, v in models.items() if v)
        scenario_text = _set_field(scenario_text, "recognizer", f"{{{inline}}}", str(source))
    scenario_name = f"{example}.yaml"
    texts = {
        scenario_name: scenario_text,
        BEHAVIOUR: behaviour_text,
        GESTURES: Path(sc.behaviour.gestures.path).read_text(),
        SCENE: Path(sc.scene.path).read_text(),
        "README.md": README.format(
            name=out.name or str(out),
            example=example,
            scenario=scenario_name,
            behaviour=BEHAVIOUR,
            gestures=GESTURES,
            scene=SCENE,
            dir=str(out),
        ),
    }
    targets = [out / name for name in texts]
    for t in targets:  # every target checked before the first is written: never half a project
        _writable_target(t)
    replaced: dict[Path, Path] = {}
    temps: list[Path] = []
    try:
        out.mkdir(parents=True, exist_ok=True)
        for t, text in zip(targets, texts.values()):
            tmp = t.with_name(f".{t.name}.init-tmp")
            tmp.write_text(text)
            temps.append(tmp)
        for t, tmp in zip(targets, temps):
            if t.exists() and t.read_text() != tmp.read_text():
                backup = _backup_name(t)
                t.replace(backup)  # the user's own file kept, under a name that says so
                replaced[t] = backup
            tmp.replace(t)
    except OSError as e:
        raise ConfigError(f"cannot write: {e.strerror}", e.filename or str(out)) from None
    finally:
        for tmp in temps:
            if tmp.exists():
                tmp.unlink()
    return Project(out, out / scenario_name, example, targets, replaced)


def _writable_target(path: Path) -> None:
    """Refuse a target init must not write: a link (it would write wherever the link points, maybe
    outside the folder), or anything but a regular file (a folder, a FIFO that would block)."""
    import stat

    try:
        mode = path.lstat().st_mode
    except FileNotFoundError:
        return
    if stat.S_ISLNK(mode):
        raise ConfigError(
            "is a link; init writes no file through a link (remove it, or init another folder)", str(path)
        )
    if not stat.S_ISREG(mode):
        kind = "a folder" if stat.S_ISDIR(mode) else "not a regular file"
        raise ConfigError(f"is {kind}; init writes a file of this name (move it, or init another folder)", str(path))


def _backup_name(path: Path) -> Path:
    """``README.md.bak``, else ``README.md.bak.2``, ...: a name no file has."""
    backup = path.with_name(path.name + ".bak")
    k = 2
    while backup.exists() or backup.is_symlink():
        backup = path.with_name(f"{path.name}.bak.{k}")
        k += 1
    return backup
