"""The ROS 2 backend's configuration (YAML), with defaults for lbr_fri_ros2_stack.

Everything a real arm's setup names is here: which arm it is (``arm:``, the iiwa by
default), the Zenoh endpoint, the key convention and ROS domain, topics, joint
names, the command style, the tool's message, and our own safety limits. The joint
names default to the arm's own URDF's (what its ``robot_state_publisher`` and
ros2_control publish), and the iiwa's to lbr_fri_ros2_stack's ``lbr_A1..lbr_A7``. Parsing needs neither zenoh nor rosbags, so
``gesturefsm check`` validates a configuration without the ``ros2`` extra.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field, replace
from pathlib import Path

from gesturefsm.safety_limits import (
    JOINT_SPEED,
    ROBOT as ROBOT_LIMITS,
    STATE_STALE,
    STATE_TRUST,
    TOOL_SPEED,
    HOLD,
    read_limits,
)
from gesturefsm.yamlio import Doc, kind_name

STYLES = ("position", "trajectory", "twist")
KEY_STYLES = ("ros2dds", "rmw_zenoh")
TOOL_TYPES = ("std_msgs/msg/Bool", "std_msgs/msg/Float64")
TWIST_UNITS = ("unitless", "speed_units")

# lbr_fri_ros2_stack: robot_name lbr, joints lbr_A1..lbr_A7, controllers in lbr_controllers.yaml,
# MoveIt Servo's servo_node in the same namespace (moveit_servo.yaml: ~/delta_twist_cmds, unitless, 0.2)
LBR_JOINTS = tuple(f"lbr_A{i}" for i in range(1, 8))
DEFAULT_TOPICS = {
    "joint_states": "/lbr/joint_states",
    "position": "/lbr/forward_position_controller/commands",
    "trajectory": "/lbr/joint_trajectory_controller/joint_trajectory",
    "twist": "/lbr/servo_node/delta_twist_cmds",
    "tool": "/lbr/tool/command",
    "contacts": "/gesturefsm/contacts",
    "reset": "/gesturefsm/reset",  # only sim-robot answers it (on <reset>/done): a run starts afresh
    "objects": "/objects/{name}/pose",
}
RESET_WAIT_S = 2.0  # a reset request unanswered this long: no sim-robot there (a real arm is never reset)
DEFAULT_ENDPOINT = "tcp/127.0.0.1:7447"  # zenoh-bridge-ros2dds's default port, on the same computer
LOCATOR = re.compile(r"^(tcp|udp|tls|quic|ws|unixsock-stream)/\S+$")
_NAME = re.compile(r"^/?[A-Za-z_~{][A-Za-z0-9_/{}]*$")


@dataclass(frozen=True)
class Security:
    """Zenoh's own protection of the link: user/password authentication, TLS (mutual with a
    client certificate), and an access-control file. Paths are absolute (resolved against
    the configuration file's folder)."""

    user: str | None = None  # both sides: who we are
    password: str | None = None
    dictionary_file: str | None = None  # the listening side: "user:password" lines it accepts
    root_ca: str | None = None  # TLS: the CA that signed the other side's certificate
    cert: str | None = None  # TLS: our certificate and key
    key: str | None = None
    mtls: bool = False  # TLS: the listening side asks the connecting one for its certificate too
    access_control: str | None = None  # a JSON5 file: Zenoh's access_control block

    @property
    def tls(self) -> bool:
        """True when TLS certificates are configured."""
        return self.root_ca is not None


@dataclass(frozen=True)
class Ros2Config:
    """How to reach a ROS 2 arm: the Zenoh endpoint, key convention, command kind and rate,
    joint and topic names, tool messages, and the staleness and speed limits (s, rad/s, m/s)."""

    endpoint: str = DEFAULT_ENDPOINT  # where the robot side's Zenoh listens (we connect)
    listen: tuple[str, ...] = ()  # where the commanding side listens too: nowhere unless asked
    security: Security = field(default_factory=lambda: Security())
    multicast: bool = False  # Zenoh multicast scouting (off: the endpoint alone)
    keys: str = "ros2dds"  # key expression convention: zenoh-bridge-ros2dds or rmw_zenoh
    namespace: str = ""  # ros2dds: the bridge's namespace option, prefixed to keys
    domain: int = 0  # ROS_DOMAIN_ID: in rmw_zenoh keys; the bridge's -d otherwise
    command: str = "position"  # position (Float64MultiArray), trajectory, twist (TwistStamped)
    rate_hz: float = 100.0
    joints: tuple[str, ...] = LBR_JOINTS  # the arm's joints as its driver names them, base first
    topics: dict = field(default_factory=lambda: dict(DEFAULT_TOPICS))
    base_frame: str = "lbr_link_0"  # twist and object poses are in this frame
    twist_units: str = "unitless"  # MoveIt Servo command_in_type
    twist_scale: tuple[float, float] = (0.2, 0.2)  # its scale: linear m/s, rotational rad/s at 1.0
    tool_type: str = "std_msgs/msg/Bool"
    tool_on: float = 1.0  # Float64 tools: the value for on and for off
    tool_off: float = 0.0
    objects: bool = True  # subscribe to the scene objects' poses
    contacts: bool = True  # subscribe to the contacts topic (sim-robot publishes it)
    stale_s: float = STATE_STALE.default  # joint state older than this: stop commanding
    trust_s: float = STATE_TRUST.default  # joint states believed once plausible this long
    hold_s: float = HOLD.default  # then hold (or send zero twists) this long, then go quiet
    connect_timeout_s: float = 10.0  # wait this long for the first trusted joint state
    max_joint_speed: float = JOINT_SPEED.default  # rad/s, as the simulated arm's controller
    max_tool_speed: float = TOOL_SPEED.default  # m/s, as the behaviours' max_speed default
    arm: object = None  # model.ArmModel: the arm at the far side (None: the default arm, the iiwa)

    @property
    def model(self):
        """The :class:`~gesturefsm.robot.model.ArmModel` at the far side."""
        from gesturefsm.robot.armfile import default_arm

        return self.arm if self.arm is not None else default_arm()

    @property
    def period(self) -> float:
        """The command period (s): 1 / ``rate_hz``."""
        return 1.0 / self.rate_hz

    def topic(self, what: str) -> str | None:
        """The topic configured for ``what`` (``joint_states``, ``position``, ``tool``, ...), or None."""
        return self.topics.get(what)

    def with_(self, **kw) -> "Ros2Config":
        """A copy with the fields ``kw`` changed."""
        return replace(self, **kw)


def _topic(d: Doc, key: str, default: str | None) -> str | None:
    if not d.has(key):
        return default
    v = d.get(key)
    if v is None:
        return None
    if not isinstance(v, str) or not _NAME.match(v) or "//" in v or v.endswith("/"):
        raise d.error(f"{d.what}.{key} must be a ROS 2 topic name like /lbr/joint_states, got {v!r}", key)
    return v if v.startswith("/") else "/" + v


def _security(d: Doc, endpoints: list[str]) -> Security:
    """The ``security:`` block: every file named must exist (relative to the configuration)."""
    tls_used = any(e.startswith(("tls/", "quic/")) for e in endpoints)
    if not d.has("security"):
        if tls_used:
            raise d.error("robot (ros2): a tls/ or quic/ endpoint needs security.tls certificates", "endpoint")
        return Security()
    sd = d.sub("security")
    sd.check_keys(["user", "password", "dictionary_file", "tls", "access_control"])
    base = Path(d.file).parent

    def path(doc: Doc, key: str) -> str | None:
        if not doc.has(key):
            return None
        p = base / doc.string(key)
        if not p.is_file():
            raise doc.error(f"{doc.what}.{key}: no such file {str(p)!r}", key)
        return str(p.resolve())

    user = sd.string("user", None) if sd.has("user") else None
    password = sd.string("password", None) if sd.has("password") else None
    if (user is None) != (password is None):
        raise sd.error("robot (ros2).security: user and password go together", "user" if user else "password")
    sec = Security(user=user, password=password, dictionary_file=path(sd, "dictionary_file"))
    if sd.has("tls"):
        td = sd.sub("tls")
        td.check_keys(["root_ca", "cert", "key", "mtls"])
        sec = replace(
            sec,
            root_ca=path(td, "root_ca"),
            cert=path(td, "cert"),
            key=path(td, "key"),
            mtls=td.boolean("mtls", False),
        )
        if sec.root_ca is None or (sec.cert is None) != (sec.key is None):
            raise td.error("robot (ros2).security.tls needs root_ca, and cert with key")
        if not tls_used:
            raise td.error("robot (ros2).security.tls: the endpoint must be tls/<host>:<port> to use it")
    elif tls_used:
        raise sd.error("robot (ros2): a tls/ or quic/ endpoint needs security.tls certificates")
    return replace(sec, access_control=path(sd, "access_control"))


def default_joints(model) -> tuple[str, ...]:
    """The joint names a ROS 2 driver of ``model`` publishes: its URDF's, but lbr_fri_ros2_stack's
    ``lbr_A1..lbr_A7`` for the iiwa (whose pybullet URDF names them otherwise)."""
    return LBR_JOINTS if model.name == "iiwa" else tuple(model.joint_names)


def parse_config(data, file: str, line: int | None = None, arm=None) -> Ros2Config:
    """A :class:`Ros2Config` from YAML data (a mapping; every field optional) for ``arm`` (an
    :class:`~gesturefsm.robot.model.ArmModel`; None: the file's ``arm:``, else the iiwa)."""
    from gesturefsm.robot.armfile import default_arm

    d = Doc(data or {}, file, "robot (ros2)", line)
    d.check_keys(
        [
            "arm",
            "endpoint",
            "listen",
            "security",
            "multicast",
            "keys",
            "namespace",
            "domain",
            "command",
            "rate_hz",
            "joints",
            "topics",
            "base_frame",
            "twist",
            "tool",
            "objects",
            "contacts",
            "stale_s",
            "trust_s",
            "hold_s",
            "connect_timeout_s",
            "max_joint_speed",
            "max_tool_speed",
        ]
    )
    c = Ros2Config()
    endpoint = d.string("endpoint", c.endpoint)
    if not LOCATOR.match(endpoint):
        raise d.error(
            f"robot (ros2).endpoint must be a Zenoh locator like tcp/192.168.1.10:7447, got {endpoint!r}", "endpoint"
        )
    listen = d.get("listen", [])
    if not isinstance(listen, list) or not all(isinstance(e, str) and LOCATOR.match(e) for e in listen):
        raise d.error(f"robot (ros2).listen must be a list of Zenoh locators, got {listen!r}", "listen")
    security = _security(d, [endpoint, *listen])
    ns = d.string("namespace", "")
    if ns and not re.match(r"^/?[A-Za-z_][A-Za-z0-9_/]*$", ns):
        raise d.error(f"robot (ros2).namespace must be a ROS namespace like /robot1, got {ns!r}", "namespace")
    if arm is None and d.has("arm"):
        from gesturefsm.robot.armfile import load_arm
        from gesturefsm.robot.robotspec import arm_value

        arm = load_arm(arm_value(d.get("arm"), file, d))
    model = arm if arm is not None else default_arm()
    n = len(model.joint_names)
    joints = d.get("joints", list(default_joints(model)))
    if (
        not isinstance(joints, list)
        or len(joints) != n
        or not all(isinstance(j, str) and j for j in joints)
        or len(set(joints)) != n
    ):
        raise d.error(
            f"robot (ros2).joints must be the {model.name}'s {n} joint names, base first, got {joints!r}", "joints"
        )
    topics = dict(DEFAULT_TOPICS)
    if d.has("topics"):
        td = d.sub("topics")
        td.check_keys(list(DEFAULT_TOPICS))
        for k in DEFAULT_TOPICS:
            topics[k] = _topic(td, k, DEFAULT_TOPICS[k])
        if topics["objects"] and "{name}" not in topics["objects"]:
            raise td.error("robot (ros2).topics.objects must contain {name}, e.g. /objects/{name}/pose", "objects")
    if topics["joint_states"] is None:
        raise d.error("robot (ros2).topics.joint_states is needed: it is the arm's state")
    command = d.string("command", c.command, choices=STYLES)
    if topics[command] is None:
        raise d.error(f"robot (ros2).topics.{command} is needed for command: {command}", "command")
    twist_units, scale = c.twist_units, c.twist_scale
    if d.has("twist"):
        tw = d.sub("twist")
        tw.check_keys(["units", "linear", "angular"])
        twist_units = tw.string("units", twist_units, choices=TWIST_UNITS)
        scale = (tw.number("linear", scale[0], min=1e-6), tw.number("angular", scale[1], min=1e-6))
    tool_type, on, off = c.tool_type, c.tool_on, c.tool_off
    if d.has("tool"):
        tl = d.sub("tool")
        tl.check_keys(["type", "on", "off"])
        tool_type = tl.string("type", tool_type, choices=TOOL_TYPES)
        on, off = tl.number("on", on), tl.number("off", off)
        if on == off:
            raise tl.error("robot (ros2).tool: on and off must differ")
    limits = read_limits(d, ROBOT_LIMITS)
    stale = limits["stale_s"]
    rate = d.number("rate_hz", c.rate_hz, min=1.0, max=1000.0)
    if stale < 2.0 / rate:
        raise d.error(f"robot (ros2).stale_s {stale} s is under two control periods at {rate} Hz", "stale_s")
    return Ros2Config(
        endpoint=endpoint,
        listen=tuple(listen),
        security=security,
        multicast=d.boolean("multicast", c.multicast),
        keys=d.string("keys", c.keys, choices=KEY_STYLES),
        namespace=ns.strip("/"),
        domain=int(d.number("domain", c.domain, min=0, max=232)),
        command=command,
        rate_hz=rate,
        joints=tuple(joints),
        topics=topics,
        base_frame=d.string("base_frame", c.base_frame if model.name == "iiwa" else model.urdf.root),
        twist_units=twist_units,
        twist_scale=scale,
        tool_type=tool_type,
        tool_on=on,
        tool_off=off,
        objects=d.boolean("objects", c.objects) and topics["objects"] is not None,
        contacts=d.boolean("contacts", c.contacts) and topics["contacts"] is not None,
        connect_timeout_s=d.number("connect_timeout_s", c.connect_timeout_s, min=0.1, max=600.0),
        arm=arm,
        **limits,
    )


def load_config(path: str | None = None, endpoint: str | None = None, arm=None) -> Ros2Config:
    """A configuration file (the defaults without one), its endpoint overridden by ``endpoint``,
    for ``arm`` (an :class:`~gesturefsm.robot.model.ArmModel`; None: the file's, else the iiwa)."""
    from gesturefsm.errors import ConfigError
    from gesturefsm.yamlio import load_yaml

    data: dict = {}
    if path:
        if not Path(path).exists():
            raise ConfigError("no such robot configuration file", path)
        data = load_yaml(path) or {}
        if not isinstance(data, dict):
            raise ConfigError(f"a ros2 robot configuration must be a mapping, got {kind_name(data)}", path, 1)
    if endpoint:
        data = {**data, "endpoint": endpoint}
    return parse_config(data, path or "--endpoint", 1 if path else None, arm)
