"""The ``rerun`` observer: the run as a Rerun recording (``.rrd``, ``gesturefsm view FILE``).

Option ``name``: the recording's name in the viewer (default: what the run is). The recorder
itself is :class:`gesturefsm.ui.rerun_recording.RerunRecorder`; it needs the viz extra, which
the check before the run asks for.
"""

from __future__ import annotations

from gesturefsm.observers import OBSERVERS, ObservedRun, ObserverKind, ObserverSpec


def _check(spec: ObserverSpec) -> None:
    from gesturefsm.ui.rerun_recording import check_output

    check_output(spec.file, spec.where)


def _open(spec: ObserverSpec, run: ObservedRun):
    from gesturefsm.ui.rerun_recording import RerunRecorder

    name = spec.options.get("name", run.what)
    return RerunRecorder(spec.file, name, run.gestures, run.engine, run.camera)


OBSERVERS.register("rerun", ObserverKind(_open, _check))
