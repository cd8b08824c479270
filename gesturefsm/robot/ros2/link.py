"""The Zenoh session under both ends of the bridge, and the count of refused samples.

The controller side connects to the endpoint (a robot computer's
zenoh-bridge-ros2dds listens there); ``sim-robot`` listens on it. Multicast
scouting is off unless the configuration turns it on, so two programs on one
machine find each other by the endpoint alone. Peer mode retries the connection
in the background: either side may start first, or come back after a restart.
"""

from __future__ import annotations

import json
import threading
from collections import Counter
from collections.abc import Callable

from gesturefsm.errors import DeviceError
from gesturefsm.robot.ros2.config import Ros2Config
from gesturefsm.robot.ros2.messages import BadMessage, Codec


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
    """The Zenoh config of a peer that listens on (``listen``) or connects to ``cfg.endpoint``."""
    import zenoh

    c = zenoh.Config()
    c.insert_json5("mode", '"peer"')
    c.insert_json5("scouting/multicast/enabled", "true" if cfg.multicast else "false")
    c.insert_json5("listen/endpoints" if listen else "connect/endpoints", json.dumps([cfg.endpoint]))
    if not listen:
        # retry quickly: a robot that restarts is back in well under a second, not the default 4 s
        c.insert_json5("connect/retry", '{"period_init_ms": 100, "period_max_ms": 500, "period_increase_factor": 2}')
        c.insert_json5("connect/timeout_ms", "-1")  # do not fail when the robot is not up yet
        c.insert_json5("connect/exit_on_failure", "false")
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
        except Exception as e:  # zenoh raises ZError for a bad or busy endpoint
            raise DeviceError(f"zenoh: cannot {'listen on' if listen else 'connect to'} {cfg.endpoint}: {e}") from None
        self.lock = threading.Lock()
        self.received: Counter = Counter()  # topic -> samples taken
        self.rejected: Counter = Counter()  # topic -> samples refused
        self.last_error: dict[str, str] = {}  # topic -> why the last one was refused
        self.sent: Counter = Counter()
        self._subs = []
        self._pubs = {}

    def publisher(self, topic: str, typename: str, must_arrive: bool = False) -> Callable[[bytes], None]:
        """A function that puts encoded samples on ``topic``. Streams (a command a period) let
        Zenoh drop a sample under congestion, as the next one supersedes it; ``must_arrive``
        ones (the tool switching) wait for room instead."""
        import zenoh

        key = self.codec.key(topic, typename)
        cc = zenoh.CongestionControl.BLOCK if must_arrive else zenoh.CongestionControl.DROP
        pub = self.session.declare_publisher(key, congestion_control=cc)
        self._pubs[topic] = pub

        def put(payload: bytes) -> None:
            att = self.codec.attachment()
            if att is None:
                pub.put(payload)
            else:
                pub.put(payload, attachment=att)
            self.sent[topic] += 1

        return put

    def subscribe(
        self, topic: str, typename: str, decode: Callable[[bytes], object], take: Callable[[object], None]
    ) -> str:
        """Call ``take(decode(payload))`` for each sample; a sample ``decode`` (or ``take``) refuses
        with :class:`BadMessage` is counted, never taken. Returns the key."""
        key = self.codec.key(topic, typename, subscribe=True)

        def on_sample(sample) -> None:
            try:
                value = decode(sample.payload.to_bytes())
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
