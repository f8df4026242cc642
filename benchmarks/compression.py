"""The compressor against ACL 2.1 on every shared clip (both profiles), as ``loligo bench compression``.

Pass its options (``--json``, ``--profile default``); run from the project folder:
``.venv/bin/python benchmarks/compression.py``.
"""

from __future__ import annotations

import sys

from loligo.cli.main import main

if __name__ == "__main__":
    sys.argv = ["loligo", "bench", "compression", *sys.argv[1:]]
    main()
