"""IK figures (issue 6): success, p50/p99 ms, max errors, cold and warm, and pybullet's IK.

    python bench/ik.py [--goals N]     (the same as `gesturefsm bench ik --json`)

Goals: >= 99% success on reachable goals, <= 1 mm and <= 1 degree, warm p50 <= 2 ms.
The last line is JSON.
"""

import sys

from gesturefsm.cli import main

if __name__ == "__main__":
    sys.exit(main(["bench", "ik", "--json", *sys.argv[1:]]))
