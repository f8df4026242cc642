"""Profiler overhead: nanoseconds per scope, decorated call and counter, with the profiler on and off.

The same table as ``loligo bench profiler`` (pass its options, e.g. ``--json`` or ``--iterations 500000``); every
figure is also given over an empty loop timed in the same run, so machine load affects them alike.
Run: ``.venv/bin/python benchmarks/profiler.py``.
"""

from __future__ import annotations

import sys

from loligo.cli.main import main

if __name__ == "__main__":
    sys.argv = ["loligo", "bench", "profiler", *sys.argv[1:]]
    main()
