"""The Zenoh session under both ends of the bridge, and the count of refused samples.

The controller side is a Zenoh client of the endpoint (a robot computer's
zenoh-bridge-ros2dds routes there) and listens nowhere; ``sim-robot`` is a router
listening on it. Multicast scouting is off unless the configuration turns it on,
so two programs on one machine find each other by the endpoint alone. The client
waits ``connect_timeout_s`` for the robot at the start, and reconnects in the
background after the robot restarts.
"""

from __future__ import annotations

import json
import threading
from collections import Counter
from collections.abc import Callable

from gesturefsm.errors import DeviceError
from gesturefsm.robot.ros2.config import Ros2Config
from gesturefsm.robot.ros2.messages import BadMessage, Codec

# bytes a sample may have before it is decoded: a JointState of 50 joints is under 2 KiB, a contacts
# list of every link pair of two arms under 16 KiB. A 20 MB sample is refused unread, in bounded time.
MAX_SAMPLE_BYTES = 64 * 1024


def sender_of(sample) -> str | None:
    """The Zenoh session a sample says it comes from (its source info), or None when it says nothing
    (a zenoh-bridge-ros2dds forwarding DDS). Stated by the sender, so it tells programs apart, not
    people: keeping strangers out is the security block's (password, mTLS, access control)."""
    info = sample.source_info
    return None if info is None else str(info.source_id.zid)


def require() -> None:
    """Fail with one line naming the install command when the ros2 extra is missing."""
    missing = []
    for mod in ("zenoh", "rosbags"):
        try:
            __import__(mod)
        except ImportError:
            missing.append({"zenoh": "eclipse-zenoh"}.get(mod, mod))
    if missing:
        from gesturefsm.install import extra

        raise DeviceError(f"the ros2 robot backend needs {' and '.join(missing)}: {extra('ros2')}")


def session_config(cfg: Ros2Config, listen: bool):
    """The Zenoh config of the side that listens on (``listen``) or connects to ``cfg.endpoint``.

    The connecting side listens on ``cfg.listen`` only (nothing by default: a Zenoh peer
    otherwise listens on every interface at a random port), and gossip scouting is off on
    both, so a stranger who reaches one side is never introduced to the other.
    """
    import zenoh

    c = zenoh.Config()
    # the listening side routes, as zenoh-bridge-ros2dds does by default; the others are its
    # clients: a client never listens, and what one sends reaches the others (robot-echo
    # beside a run) through the router, never by a connection of their own
    c.insert_json5("mode", '"router"' if listen else '"client"')
    c.insert_json5("scouting/multicast/enabled", "true" if cfg.multicast else "false")
    c.insert_json5("scouting/gossip/enabled", "false")
    if listen:
        c.insert_json5("listen/endpoints", json.dumps([cfg.endpoint, *cfg.listen]))
    else:
        if cfg.listen:  # asked for: a peer, which listens there (and only there) too
            c.insert_json5("mode", '"peer"')
        c.insert_json5("listen/endpoints", json.dumps(list(cfg.listen)))
        c.insert_json5("connect/endpoints", json.dumps([cfg.endpoint]))
        # retry quickly: a robot that restarts is back in well under a second, not the default 4 s
        c.insert_json5("connect/retry", '{"period_init_ms": 100, "period_max_ms": 500, "period_increase_factor": 2}')
        # the robot may start after us, but not never: opening fails after connect_timeout_s
        c.insert_json5("connect/timeout_ms", str(int(cfg.connect_timeout_s * 1000)))
        c.insert_json5("connect/exit_on_failure", "true")
    sec = cfg.security
    if sec.user is not None:
        c.insert_json5("transport/auth/usrpwd/user", json.dumps(sec.user))
        c.insert_json5("transport/auth/usrpwd/password", json.dumps(sec.password))
    if sec.dictionary_file is not None:
        c.insert_json5("transport/auth/usrpwd/dictionary_file", json.dumps(sec.dictionary_file))
    if sec.tls:
        tls = {"root_ca_certificate": sec.root_ca, "enable_mtls": sec.mtls}
        if sec.cert is not None:
            side = "listen" if listen else "connect"
            tls |= {f"{side}_certificate": sec.cert, f"{side}_private_key": sec.key}
        for k, v in tls.items():
            c.insert_json5(f"transport/link/tls/{k}", json.dumps(v))
    if sec.access_control is not None:
        with open(sec.access_control, encoding="utf-8") as f:
            c.insert_json5("access_control", f.read())
    return c


class Link:
    """One Zenoh session with typed publishers and validating subscribers."""

    def __init__(self, cfg: Ros2Config, listen: bool = False):
        require()
        import zenoh

        self.cfg = cfg
        self.codec = Codec(cfg)
        try:
            self.session = zenoh.open(session_config(cfg, listen))
        except Exception as e:  # zenoh raises ZError for a bad or busy endpoint, or nobody there
            if listen:
                raise DeviceError(f"zenoh: cannot listen on {cfg.endpoint}: {e}") from None
            raise DeviceError(
                f"zenoh: nothing answered at {cfg.endpoint} within {cfg.connect_timeout_s:g} s (or it refused our "
                "credentials): is the robot's zenoh-bridge-ros2dds (or gesturefsm sim-robot --ros2) running?"
            ) from None
        self.lock = threading.Lock()
        self.received: Counter = Counter()  # topic -> samples taken
        self.rejected: Counter = Counter()  # topic -> samples refused
        self.last_error: dict[str, str] = {}  # topic -> why the last one was refused
        self.sent: Counter = Counter()
        self._subs = []
        self._pubs = {}
        self.zid = str(self.session.zid())  # ours: every sample we put says so
        # told once a topic when a sample there is too big to read (the arm makes it a fault event)
        self.report: Callable[[str], None] | None = None
        self._oversized: set[str] = set()

    def publisher(self, topic: str, typename: str, must_arrive: bool = False) -> Callable[[bytes], None]:
        """A function that puts encoded samples on ``topic``. Streams (a command a period) let
        Zenoh drop a sample under congestion, as the next one supersedes it; ``must_arrive``
        ones (the tool switching) wait for room instead."""
        import zenoh

        key = self.codec.key(topic, typename)
        cc = zenoh.CongestionControl.BLOCK if must_arrive else zenoh.CongestionControl.DROP
        pub = self.session.declare_publisher(key, congestion_control=cc)
        self._pubs[topic] = pub

        sn = [0]

        def put(payload: bytes) -> None:
            sn[0] += 1
            info = zenoh.SourceInfo(pub.id, sn[0])  # who sent it: the far side tells controllers apart
            att = self.codec.attachment()
            if att is None:
                pub.put(payload, source_info=info)
            else:
                pub.put(payload, attachment=att, source_info=info)
            self.sent[topic] += 1

        return put

    def subscribe(
        self,
        topic: str,
        typename: str,
        decode: Callable[[bytes], object],
        take: Callable[..., None],
        with_sender: bool = False,
    ) -> str:
        """Call ``take(decode(payload))`` for each sample (``take(value, sender)`` with
        ``with_sender``: see :func:`sender_of`); a sample over :data:`MAX_SAMPLE_BYTES`, or one
        ``decode`` (or ``take``) refuses with :class:`BadMessage`, is counted, never taken. Returns the key."""
        key = self.codec.key(topic, typename, subscribe=True)

        def on_sample(sample) -> None:
            try:
                size = len(sample.payload)
                if size > MAX_SAMPLE_BYTES:
                    why = f"a sample of {size} bytes, over the limit of {MAX_SAMPLE_BYTES}: not read"
                    if self.report is not None and topic not in self._oversized:
                        self._oversized.add(topic)
                        self.report(f"{topic}: {why}")
                    raise BadMessage(why)
                value = decode(sample.payload.to_bytes())
                if with_sender:
                    take(value, sender_of(sample))
                else:
                    take(value)
            except BadMessage as e:
                with self.lock:
                    self.rejected[topic] += 1
                    self.last_error[topic] = str(e)
                return
            with self.lock:
                self.received[topic] += 1

        self._subs.append(self.session.declare_subscriber(key, on_sample))
        return key

    def stats(self) -> dict:
        """Samples received, rejected and sent per topic, and each topic's last error."""
        with self.lock:
            return {
                "received": dict(self.received),
                "rejected": dict(self.rejected),
                "sent": dict(self.sent),
                "last_error": dict(self.last_error),
            }

    def close(self) -> None:
        """Undeclare the subscribers and close the session (errors of a lost peer ignored)."""
        for s in self._subs:
            try:
                s.undeclare()
            except Exception:  # closing a session that already lost its peer
                pass
        self._subs = []
        try:
            self.session.close()
        except Exception:
            pass
