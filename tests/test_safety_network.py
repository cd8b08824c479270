"""Nobody else in by default: real Zenoh sessions on loopback, checked by the sockets this
process holds, and a stranger without the credentials (user/password, or mutual TLS) that
can neither read the arm's state nor command it."""

import subprocess
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("zenoh")
pytest.importorskip("rosbags")
psutil = pytest.importorskip("psutil")

from ros2_peers import FarSide, Stranger, free_port, wait_for  # noqa: E402

from gesturefsm.errors import ConfigError, DeviceError  # noqa: E402
from gesturefsm.robot.ros2.backend import Ros2Arm  # noqa: E402
from gesturefsm.robot.ros2.config import load_config, parse_config  # noqa: E402
from gesturefsm.robot.scene import load_scene  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SCENE = load_scene(ROOT / "scenes" / "pick_place.yaml")


def listening() -> set[tuple[str, int]]:
    return {(c.laddr.ip, c.laddr.port) for c in psutil.Process().net_connections("inet") if c.status == "LISTEN"}


def write_config(folder: Path, name: str, body: str):
    p = folder / f"{name}.yaml"
    p.write_text(body)
    return load_config(str(p))


def certificates(folder: Path) -> None:
    """A throwaway CA and a server and a client certificate for localhost, made now (never committed)."""

    def run(*args):
        subprocess.run(["openssl", *args], cwd=folder, check=True, capture_output=True)

    ec = ["-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes"]
    run("req", "-x509", *ec, "-keyout", "ca.key", "-out", "ca.pem", "-days", "1", "-subj", "/CN=test ca")
    for n in ("server", "client"):
        run("req", *ec, "-keyout", f"{n}.key", "-out", f"{n}.csr", "-subj", f"/CN={n}")
        (folder / f"{n}.ext").write_text(
            "subjectAltName=DNS:localhost,IP:127.0.0.1\nbasicConstraints=CA:FALSE\n"
            "extendedKeyUsage=serverAuth,clientAuth\n"
        )
        sign = ["-req", "-in", f"{n}.csr", "-CA", "ca.pem", "-CAkey", "ca.key", "-CAcreateserial", "-days", "1"]
        run("x509", *sign, "-out", f"{n}.pem", "-extfile", f"{n}.ext")


def test_by_default_nothing_listens_beyond_the_robots_loopback_endpoint():
    port = free_port()
    cfg = parse_config({"endpoint": f"tcp/127.0.0.1:{port}", "connect_timeout_s": 60.0}, "test")
    before = listening()
    far = FarSide(cfg, SCENE)
    robot = Ros2Arm(cfg)
    try:
        robot.step(robot.q())
        # the sim-robot listens where it is told; the commanding side listens nowhere
        assert listening() - before == {("127.0.0.1", port)}
    finally:
        robot.close()
        far.close()


def stranger_tries(cfg_stranger, far: FarSide, robot: Ros2Arm, topic_states: str) -> tuple[int, np.ndarray]:
    """A peer without the credentials listens to the joint states and commands the arm while the
    real controller keeps hearing it: what it heard, and how far the arm moved."""
    stranger = Stranger(cfg_stranger)
    q0 = far.robot.sim.q()
    try:
        n0 = robot.link.stats()["received"][topic_states]

        def keep_trying() -> bool:
            stranger.command(q0 + 0.5)
            return robot.link.stats()["received"][topic_states] > n0 + 100

        wait_for(keep_trying, what="100 more states at the real controller", poll=0.01)
        return stranger.heard, far.robot.sim.q() - q0
    finally:
        stranger.close()


def test_with_user_password_a_stranger_can_neither_read_nor_command(tmp_path):
    port = free_port()
    (tmp_path / "users.txt").write_text("gesturefsm:s3cret-for-the-test\n")
    base = f"endpoint: tcp/127.0.0.1:{port}\nconnect_timeout_s: 60\n"
    arm_cfg = write_config(
        tmp_path,
        "arm",
        base + "security: {user: gesturefsm, password: s3cret-for-the-test, dictionary_file: users.txt}\n",
    )
    ours = write_config(tmp_path, "ours", base + "security: {user: gesturefsm, password: s3cret-for-the-test}\n")
    far = FarSide(arm_cfg, SCENE)
    robot = Ros2Arm(ours)
    try:
        topic = ours.topic("joint_states")
        for who in (
            write_config(tmp_path, "none", base),
            write_config(tmp_path, "wrong", base + "security: {user: gesturefsm, password: guessed}\n"),
        ):
            heard, moved = stranger_tries(who, far, robot, topic)
            assert heard == 0 and np.abs(moved).max() < 1e-3
        assert far.robot.stats()["received"].get(ours.topic("position"), 0) == 0
        # our own client without them: one line, in bounded time
        with pytest.raises(
            DeviceError, match=r"^zenoh: nothing answered at tcp/127.0.0.1:\d+ within 1 s \(or it refused"
        ):
            Ros2Arm(write_config(tmp_path, "ours_without", base.replace("60", "1")))
    finally:
        robot.close()
        far.close()


def test_with_mutual_tls_a_peer_without_a_client_certificate_can_neither_read_nor_command(tmp_path):
    certificates(tmp_path)
    port = free_port()
    base = f"endpoint: tls/localhost:{port}\nconnect_timeout_s: 60\n"
    arm_cfg = write_config(
        tmp_path, "arm", base + "security: {tls: {root_ca: ca.pem, cert: server.pem, key: server.key, mtls: true}}\n"
    )
    ours = write_config(
        tmp_path, "ours", base + "security: {tls: {root_ca: ca.pem, cert: client.pem, key: client.key, mtls: true}}\n"
    )
    far = FarSide(arm_cfg, SCENE)
    before = listening()
    robot = Ros2Arm(ours)
    try:
        assert listening() - before == set()
        stranger = write_config(tmp_path, "stranger", base + "security: {tls: {root_ca: ca.pem, mtls: true}}\n")
        heard, moved = stranger_tries(stranger, far, robot, ours.topic("joint_states"))
        assert heard == 0 and np.abs(moved).max() < 1e-3
    finally:
        robot.close()
        far.close()


def test_a_bad_security_block_names_its_file_line_and_field(tmp_path):
    cfg = tmp_path / "r.yaml"
    cfg.write_text("endpoint: tcp/127.0.0.1:7447\nsecurity:\n  user: me\n")
    with pytest.raises(ConfigError) as e:
        load_config(str(cfg))
    assert str(e.value) == f"{cfg}:3: robot (ros2).security: user and password go together"
    cfg.write_text("endpoint: tls/localhost:7447\nsecurity:\n  tls: {root_ca: missing.pem}\n")
    with pytest.raises(ConfigError) as e:
        load_config(str(cfg))
    assert str(e.value) == f"{cfg}:3: robot (ros2).security.tls.root_ca: no such file {str(tmp_path / 'missing.pem')!r}"
    cfg.write_text("endpoint: tls/localhost:7447\n")
    with pytest.raises(ConfigError) as e:
        load_config(str(cfg))
    assert str(e.value) == f"{cfg}:1: robot (ros2): a tls/ or quic/ endpoint needs security.tls certificates"
