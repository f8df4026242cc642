"""Crowd: frame time of the animation player plus the scene graph at about 90 000 bones per frame, 1 and 2 threads.

The same table as ``loligo bench crowd`` (pass its options, e.g. ``--json`` or ``--frames 400``); the thread counts'
frames are interleaved in one run, so machine load affects them alike. Target: under 3 ms with 2 threads.
Run: ``.venv/bin/python benchmarks/crowd.py``.
"""

from __future__ import annotations

import sys

from loligo.cli.main import main

if __name__ == "__main__":
    sys.argv = ["loligo", "bench", "crowd", *sys.argv[1:]]
    main()
