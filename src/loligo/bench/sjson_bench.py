"""SJSON reading speed: ``loligo.sjson.loads`` against the stdlib ``json`` and the PyPI ``sjson`` package.

For each file the equivalent JSON text is made once, before timing; the three readers are then timed in turns
(so that load from other processes affects them alike) and the best of several runs of each is kept. The three
values are checked to be equal, so the comparison is between readers that do the same job.
"""

from __future__ import annotations

import importlib
import json
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from loligo import sjson
from loligo.bench.shared import shared_dir

#: The clips the issue names: the largest ACL clip (1.9 MB) and the second largest.
DEFAULT_FILES = ("104_30.acl.sjson", "49_15.acl.sjson")
#: Targets from the issue: MB/s of loligo.sjson and speed-up over the PyPI package.
TARGET_MB_PER_S = 20.0
TARGET_SPEEDUP = 5.0


def default_paths() -> list[Path]:
    """The default clips in the shared data folder beside the project (``../shared/data/acl``)."""
    return [shared_dir() / "data" / "acl" / name for name in DEFAULT_FILES]


def _peer() -> Any:
    """The PyPI ``sjson`` module (a development dependency), or None when it is not installed."""
    try:
        return importlib.import_module("sjson")
    except ImportError:
        return None


def _seconds(read: Callable[[str], Any], text: str) -> float:
    start = time.perf_counter()
    read(text)
    return time.perf_counter() - start


def run(
    paths: Sequence[Path],
    repeats: int = 5,
    peer_repeats: int = 3,
    on_step: Callable[[], None] | None = None,
) -> dict[str, Any]:
    """Time the readers on each file; ``repeats`` runs of loligo and json, ``peer_repeats`` of the PyPI package.

    Returns ``{"rows": [...], "repeats", "peer_repeats", "peer_version", targets}``; each row has ``file``,
    ``mb`` (10**6 bytes of SJSON), ``loligo_mb_s``, ``json_mb_s`` (over the size of the JSON text),
    ``peer_mb_s`` and ``speedup_vs_peer`` (None when the PyPI package is not installed) and ``meets_targets``.
    ``on_step`` is called after each timed run.
    """
    peer = _peer()
    rows = []
    for path in paths:
        data = Path(path).read_bytes()
        text = data.decode("utf-8")
        value = sjson.loads(text)
        json_text = json.dumps(value)
        if json.loads(json_text) != value or (peer is not None and peer.loads(text) != value):
            raise AssertionError(f"{path}: the readers disagree on the value")
        best = {"loligo": float("inf"), "json": float("inf"), "peer": float("inf")}
        for attempt in range(max(repeats, peer_repeats)):
            if attempt < repeats:
                best["loligo"] = min(best["loligo"], _seconds(sjson.loads, text))
                best["json"] = min(best["json"], _seconds(json.loads, json_text))
                if on_step:
                    on_step()
            if peer is not None and attempt < peer_repeats:
                best["peer"] = min(best["peer"], _seconds(peer.loads, text))
                if on_step:
                    on_step()
        mb = len(data) / 1e6
        loligo_mb_s = mb / best["loligo"]
        speedup = best["peer"] / best["loligo"] if peer is not None else None
        rows.append(
            {
                "file": Path(path).name,
                "mb": mb,
                "loligo_mb_s": loligo_mb_s,
                "json_mb_s": len(json_text.encode()) / 1e6 / best["json"],
                "peer_mb_s": mb / best["peer"] if peer is not None else None,
                "speedup_vs_peer": speedup,
                "meets_targets": loligo_mb_s >= TARGET_MB_PER_S and (speedup is None or speedup >= TARGET_SPEEDUP),
            }
        )
    return {
        "rows": rows,
        "repeats": repeats,
        "peer_repeats": peer_repeats,
        "peer_version": getattr(peer, "__version__", None),
        "target_mb_s": TARGET_MB_PER_S,
        "target_speedup": TARGET_SPEEDUP,
    }


def steps(paths: Sequence[Path], repeats: int, peer_repeats: int) -> int:
    """How many times :func:`run` calls ``on_step`` (for a progress bar)."""
    return len(paths) * (repeats + (peer_repeats if _peer() is not None else 0))
