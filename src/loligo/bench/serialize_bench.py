"""Archive benchmark: big arrays (against one memory copy and ``np.save``) and small values (against bare
``struct`` calls), each write and read timed in the same run, best of several repeats.

The baselines are what a program would do without the archive, so the ratios say what the archive's checks,
header and checksum cost; absolute times depend on the machine and its load.
"""

from __future__ import annotations

import io
import struct
import time
from collections.abc import Callable

import numpy as np

from loligo.serialize import Archive, dumps, loads

MAGIC = b"LBENCH"
_U32 = struct.Struct("<I")


class ArrayResource:
    """One big float32 array, as a compiled animation's key data would be."""

    data: np.ndarray | None = None

    def serialize(self, ar: Archive) -> None:
        self.data = ar.array(self.data, dtype=np.float32, ndim=2)


class ValueResource:
    """Many small values, one u32 call each, as a resource's headers and tables would be."""

    def __init__(self, count: int) -> None:
        self.values = [0] * count

    def serialize(self, ar: Archive) -> None:
        values = self.values
        for i in range(len(values)):
            values[i] = ar.u32(values[i])


def _best(fn: Callable[[], object], repeats: int, on_step: Callable[[], None] | None) -> tuple[float, object]:
    best, out = np.inf, None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    if on_step:
        on_step()
    return best, out


def _struct_write(values: list[int]) -> bytes:
    buf = bytearray()
    for v in values:
        buf += _U32.pack(v)
    return bytes(buf)


def _struct_read(data: bytes, count: int) -> list[int]:
    unpack_from = _U32.unpack_from
    return [unpack_from(data, 4 * i)[0] for i in range(count)]


def _np_save(a: np.ndarray) -> bytes:
    f = io.BytesIO()
    np.save(f, a, allow_pickle=False)
    return f.getvalue()


def run(
    array_mb: float = 64.0, values: int = 100_000, repeats: int = 5, on_step: Callable[[], None] | None = None
) -> dict:
    """Time dumps/loads of a ``(rows, 1024)`` float32 array of about ``array_mb`` MB and of ``values`` u32.

    Returns ``{"array_bytes", "values", "repeats", "round_trips_exact", "arrays": {...}, "small": {...}}``:
    ``arrays`` holds seconds for ``dumps``, ``loads`` (zero-copy view, checksum included), ``copy``
    (``tobytes``: one memory copy), ``np_save``, ``np_load``, and ``GB/s`` and ratio fields;
    ``small`` holds nanoseconds per value for the archive's write and read and for bare ``struct`` loops, and
    their ratios. ``on_step`` is called after each of the 9 measurements.
    """
    rows = max(1, int(array_mb * 2**20) // 4096)
    big = ArrayResource()
    big.data = np.random.default_rng(0).random((rows, 1024), dtype=np.float32)
    nbytes = big.data.nbytes
    t_dumps, blob = _best(lambda: dumps(big, MAGIC, 1), repeats, on_step)
    t_loads, back = _best(lambda: loads(blob, ArrayResource, MAGIC, 1), repeats, on_step)
    t_copy, _ = _best(big.data.tobytes, repeats, on_step)
    t_save, saved = _best(lambda: _np_save(big.data), repeats, on_step)
    t_load, _ = _best(lambda: np.load(io.BytesIO(saved)), repeats, on_step)

    small = ValueResource(values)
    small.values = list(range(values))
    t_write, packed = _best(lambda: dumps(small, MAGIC, 1), repeats, on_step)
    t_read, small_back = _best(lambda: loads(packed, lambda: ValueResource(values), MAGIC, 1), repeats, on_step)
    t_struct_write, raw = _best(lambda: _struct_write(small.values), repeats, on_step)
    t_struct_read, _ = _best(lambda: _struct_read(raw, values), repeats, on_step)

    exact = bool(np.array_equal(back.data, big.data)) and small_back.values == small.values  # type: ignore[union-attr]
    gbs = nbytes / 1e9
    return {
        "array_bytes": nbytes,
        "values": values,
        "repeats": repeats,
        "round_trips_exact": exact,
        "arrays": {
            "dumps_seconds": t_dumps,
            "loads_seconds": t_loads,
            "copy_seconds": t_copy,
            "np_save_seconds": t_save,
            "np_load_seconds": t_load,
            "dumps_gb_per_s": gbs / t_dumps,
            "loads_gb_per_s": gbs / t_loads,
            "dumps_vs_copy": t_dumps / t_copy,
            "loads_vs_copy": t_loads / t_copy,
            "dumps_vs_np_save": t_dumps / t_save,
            "loads_vs_np_load": t_loads / t_load,
        },
        "small": {
            "write_ns": t_write / values * 1e9,
            "read_ns": t_read / values * 1e9,
            "struct_write_ns": t_struct_write / values * 1e9,
            "struct_read_ns": t_struct_read / values * 1e9,
            "write_vs_struct": t_write / t_struct_write,
            "read_vs_struct": t_read / t_struct_read,
        },
    }
