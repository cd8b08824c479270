"""Fuzzing every loader: bad content gives our ConfigError / DataError, never another exception.

A bounded number of examples runs in CI (``GESTUREFSM_FUZZ_EXAMPLES``, default 25 per
test, a few seconds each); ``python bench/fuzz.py`` runs many more.
"""

import copy
import io
import json
import os
from itertools import islice
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gesturefsm.checks import check_file
from gesturefsm.errors import ConfigError
from gesturefsm.hand.leapjs import load_leapjs
from gesturefsm.hand.recording import load_recording, save_recording
from gesturefsm.hand.scripts import load_script
from gesturefsm.hand.synthetic import SyntheticHand, Variability
from gesturefsm.machine.behaviour import parse_behaviour
from gesturefsm.recognize import modelcard
from gesturefsm.recognize.dynamic import model as dynamicmodel
from gesturefsm.recognize.dynamic.model import DynamicModel, Options
from gesturefsm.recognize.rules.gestureset import parse_gestures
from gesturefsm.recognize.dynamic.trajectory import TrajectorySpec
from gesturefsm.robot.scene import parse_scene
from gesturefsm.scenario.spec import parse_scenario
from gesturefsm.yamlio import load_yaml, loads, strip_lines

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = int(os.environ.get("GESTUREFSM_FUZZ_EXAMPLES", 25))
FUZZ = settings(
    max_examples=EXAMPLES,
    deadline=None,
    derandomize="GESTUREFSM_FUZZ_EXAMPLES" not in os.environ,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow, HealthCheck.data_too_large],
)

# any value a YAML or JSON document can hold, odd ones included
leaves = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(10**30), 10**30),
    st.floats(allow_nan=False),
    st.text(max_size=12),
    st.just(""),
    st.just("nan"),
    st.just(".inf"),
    st.just(-1),
    st.just(0),
)
values = st.recursive(
    leaves,
    lambda inner: st.one_of(st.lists(inner, max_size=4), st.dictionaries(st.text(max_size=8), inner, max_size=4)),
    max_leaves=12,
)


def _paths(tree, prefix=()):
    """Every place in a tree, as a key path."""
    yield prefix
    if isinstance(tree, dict):
        for k, v in tree.items():
            yield from _paths(v, prefix + (k,))
    elif isinstance(tree, list):
        for i, v in enumerate(tree):
            yield from _paths(v, prefix + (i,))


def _mutate(tree, data, n=3):
    """``tree`` with up to ``n`` places replaced by random values (or deleted)."""
    tree = copy.deepcopy(tree)
    for _ in range(data.draw(st.integers(1, n))):
        places = [p for p in _paths(tree) if p]
        if not places:
            return data.draw(values)
        path = data.draw(st.sampled_from(places))
        parent = tree
        for k in path[:-1]:
            parent = parent[k]
        if data.draw(st.booleans()) and isinstance(parent, dict):
            del parent[path[-1]]
        else:
            parent[path[-1]] = data.draw(values)
    return tree


def _only_ours(fn, *args, where=None) -> None:
    """``fn(*args)`` either accepts the content or raises our error, whose one line names
    ``where`` (the file) when given; any other exception fails the test as it propagates."""
    try:
        fn(*args)
    except ConfigError as e:  # DataError is a ConfigError; Problems holds several, a line each
        for one in getattr(e, "errors", [e]):
            message = str(one)
            assert message and "\n" not in message.strip(), message
            if where is not None:
                assert str(where) in message, message


YAML_FILES = {
    "gestures": (ROOT / "gestures" / "thesis.yaml", parse_gestures),
    "scene": (ROOT / "scenes" / "all_tasks.yaml", parse_scene),
    "behaviour": (ROOT / "behaviours" / "thesis.yaml", parse_behaviour),
    "scenario": (ROOT / "examples" / "pick_place.yaml", parse_scenario),
}


@pytest.mark.parametrize("kind", list(YAML_FILES))
@FUZZ
@given(data=st.data())
def test_fuzzed_yaml_files_give_config_errors_only(kind, data):
    path, parse = YAML_FILES[kind]
    tree = strip_lines(load_yaml(path))
    mutated = _mutate(tree, data)
    text = yaml.safe_dump(mutated, sort_keys=False)
    # parse the text as a file next to the original would be (relative paths resolve the same)
    _only_ours(lambda: parse(loads(text, str(path)), str(path)), where=path)


@FUZZ
@given(raw=st.binary(max_size=300))
def test_fuzzed_yaml_bytes_give_config_errors_only(tmp_path, raw):
    f = tmp_path / "x.yaml"
    f.write_bytes(b"version: 1\nstatic:\n" + raw)
    _only_ours(check_file, f, where=f)


@pytest.fixture(scope="module")
def leap_frame():
    f = Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "guinevere" / "03" / "C_swipe_down-4.json"
    if not f.exists():
        pytest.skip("../shared/data is not next to the repository")
    return json.loads(f.read_text())["data"][:3]


@FUZZ
@given(data=st.data())
def test_fuzzed_leapjs_json_gives_data_errors_only(tmp_path, leap_frame, data):
    doc = _mutate({"frames": 3, "data": leap_frame}, data, n=5)
    text = json.dumps(doc)
    if data.draw(st.booleans()):  # and broken text: cut, or a byte changed
        cut = data.draw(st.integers(0, len(text)))
        text = text[:cut] + data.draw(st.text(max_size=3)) + text[cut + 1 :]
    f = tmp_path / "r.json"
    f.write_text(text)
    _only_ours(load_leapjs, f, where=f)


@pytest.fixture(scope="module")
def npz_bytes(tmp_path_factory):
    frames = list(SyntheticHand([{"pose": "point", "hold": 0.1}], Variability.perfect(0)))
    path = save_recording(tmp_path_factory.mktemp("npz") / "r.npz", frames, user="u", label="point")
    return path.read_bytes()


@FUZZ
@given(data=st.data())
def test_fuzzed_npz_gives_data_errors_only(tmp_path, npz_bytes, data):
    raw = bytearray(npz_bytes)
    how = data.draw(st.sampled_from(["flip", "cut", "array"]))
    if how == "flip":
        for _ in range(data.draw(st.integers(1, 8))):
            raw[data.draw(st.integers(0, len(raw) - 1))] = data.draw(st.integers(0, 255))
    elif how == "cut":
        raw = raw[: data.draw(st.integers(0, len(raw)))]
    else:  # a well-formed zip whose arrays are wrong: another dtype, shape or header
        with np.load(io.BytesIO(bytes(raw))) as z:
            arrays = {k: z[k] for k in z.files}
        name = data.draw(st.sampled_from(sorted(arrays)))
        kind = data.draw(st.sampled_from(["<U3", "<f8", "<i8", "|b1", "<f4"]))
        shape = tuple(data.draw(st.lists(st.integers(0, 4), max_size=3)))
        arrays[name] = np.zeros(shape, dtype=kind)
        if name != "header" and data.draw(st.booleans()):
            arrays["header"] = np.frombuffer(json.dumps(data.draw(values)).encode(), np.uint8)
        buf = io.BytesIO()
        np.savez(buf, **arrays)
        raw = bytearray(buf.getvalue())
    f = tmp_path / "r.npz"
    f.write_bytes(bytes(raw))
    _only_ours(load_recording, f, where=f)


@pytest.fixture(scope="module")
def model_dir(tmp_path_factory):
    spec = TrajectorySpec()
    templates = np.random.default_rng(1).normal(size=(4, spec.length // 2, spec.width))
    m = DynamicModel(
        spec,
        Options(),
        ["a", "b"],
        templates,
        np.array([0, 0, 1, 1]),
        temperature=1.0,
        margin_fit=(1.0, 0.0),
        reject=3.0,
    )
    return dynamicmodel.save(m, tmp_path_factory.mktemp("model") / "d")


@FUZZ
@given(data=st.data())
def test_fuzzed_model_cards_give_config_errors_only(tmp_path, model_dir, data):
    card = json.loads((model_dir / "card.json").read_text())
    out = tmp_path / "d"
    out.mkdir(exist_ok=True)
    (out / "weights.safetensors").write_bytes((model_dir / "weights.safetensors").read_bytes())
    mutated = _mutate(card, data, n=3)
    reseal = data.draw(st.booleans()) and isinstance(mutated, dict)
    try:
        text = json.dumps(modelcard.seal(mutated) if reseal else mutated)
    except ValueError:  # an infinity cannot be sealed (canonical JSON has none): written unsealed, as "Infinity"
        text = json.dumps(mutated)
    (out / "card.json").write_text(text)
    _only_ours(check_file, out, where=out)


@FUZZ
@given(
    var=st.dictionaries(st.sampled_from(sorted(Variability.__dataclass_fields__)), values, max_size=4),
    steps=st.lists(
        st.one_of(values, st.fixed_dictionaries({"pose": st.sampled_from(["point", "grab", "x"]), "hold": values})),
        min_size=1,
        max_size=3,
    ),
)
def test_fuzzed_scripts_give_config_errors_only(tmp_path, var, steps):
    f = tmp_path / "s.yaml"
    f.write_text(yaml.safe_dump({"variability": var, "steps": steps}))

    def run():
        s, v = load_script(f)
        src = SyntheticHand(s, Variability(**{"seed": 0, **v}), str(f))
        list(islice(iter(src), 300))  # rate_hz: -100 used to loop forever here

    _only_ours(run)
