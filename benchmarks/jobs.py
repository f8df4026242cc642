"""Job system: 2-thread speed-up of a Numba nogil kernel fanned out by parallel_for, and microseconds per empty job.

The same table as ``loligo bench jobs`` (pass its options, e.g. ``--json`` or ``--repeats 9``); the thread counts
are interleaved in one run and the best pass of each is kept, so machine load affects them alike.
Run: ``.venv/bin/python benchmarks/jobs.py``.
"""

from __future__ import annotations

import sys

from loligo.cli.main import main

if __name__ == "__main__":
    sys.argv = ["loligo", "bench", "jobs", *sys.argv[1:]]
    main()
