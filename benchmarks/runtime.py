"""Run-time playback: a crowd of about 90 000 bones on 1 and 2 threads, random seeks, bytes touched and memory
per instance, against a plain NumPy player and scipy's Slerp on the raw samples, in one run.

The same table as ``loligo bench runtime`` (pass its options, e.g. ``--json`` or ``--repeats 9``).
Run: ``.venv/bin/python benchmarks/runtime.py``.
"""

from __future__ import annotations

import sys

from loligo.cli.main import main

if __name__ == "__main__":
    sys.argv = ["loligo", "bench", "runtime", *sys.argv[1:]]
    main()
