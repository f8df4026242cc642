"""SJSON reading speed: loligo.sjson against the stdlib json (same data as JSON) and the PyPI sjson package.

The same table as ``loligo bench sjson`` (pass its options, e.g. ``--json`` or ``--repeats 9``); run from the
project folder: ``.venv/bin/python benchmarks/sjson.py``.
"""

from __future__ import annotations

import sys
from pathlib import Path

if __name__ == "__main__":
    # Python puts this folder first on the path, where this very file would shadow the PyPI `sjson` package.
    here = Path(__file__).resolve().parent
    sys.path[:] = [entry for entry in sys.path if Path(entry or ".").resolve() != here]

    from loligo.cli.main import main

    sys.argv = ["loligo", "bench", "sjson", *sys.argv[1:]]
    main()
