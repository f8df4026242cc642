"""Gameplay: island build time for 10 000 / 100 000 events, and the pickup scene's frame time serial vs parallel
(Numba and Lua handlers) without a player and with the player island and its two remedies.

The same tables as ``loligo bench gameplay`` (pass its options, e.g. ``--json`` or ``--frames 60``); thread
counts are interleaved in one run. Run: ``.venv/bin/python benchmarks/gameplay.py``.
"""

from __future__ import annotations

import sys

from loligo.cli.main import main

if __name__ == "__main__":
    sys.argv = ["loligo", "bench", "gameplay", *sys.argv[1:]]
    main()
