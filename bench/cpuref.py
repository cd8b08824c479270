"""How fast a machine runs plain Python: the speed reference printed beside every timing figure.

Imported by bench/benchlib.py (``from cpuref import python_ns``): the same run gives
different wall times on machines of different speed, and a shared machine is slower
again. ``python_ns`` is the time of one step of a plain Python loop (``s += i``): ~30-50
ns on a current desktop core, 50-250 ns on a shared 2-core cloud machine.

    python bench/cpuref.py
"""

import json
import time


def python_ns(steps: int = 2_000_000, repeat: int = 3) -> float:
    """The best of ``repeat`` timings of a ``steps``-step Python loop, in ns a step."""
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        s = 0
        for i in range(steps):
            s += i
        best = min(best, (time.perf_counter() - t0) / steps * 1e9)
    return round(best, 1)


if __name__ == "__main__":
    print(json.dumps({"python_loop_ns": python_ns()}))
