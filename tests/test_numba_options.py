"""The compile options of the hot kernels hold: no reference counting, and an on-disk cache that sees the
modules a kernel compiles in."""

from __future__ import annotations

import importlib

import numpy as np
import pytest
from numba import njit

from loligo.anim.runtime import playback_job
from loligo.numba_options import KERNEL_OPTIONS, NO_REFERENCE_COUNTING, sources_digest

# Every module whose cached Numba code compiles in functions of other modules.
CACHED_CALLERS = [
    "loligo.anim.runtime.playback_job",
    "loligo.anim.runtime.formats",
    "loligo.anim.offline.grid",
    "loligo.anim.offline.objspace",
    "loligo.engine.scene_graph",
]


def _llvm(dispatcher) -> str:
    return "\n".join(dispatcher.inspect_llvm().values())


def _sum_of_views(a):
    total = 0.0
    for i in range(a.shape[0]):
        row = a[i]  # a view: reference counted unless the flag holds
        total += row[0]
    return total


def test_the_kernels_count_no_references():
    # A Numba that stops honouring the private flag would compile the counting back in (or refuse the option).
    counted = njit(_sum_of_views)
    uncounted = njit(**NO_REFERENCE_COUNTING)(_sum_of_views)
    a = np.ones((3, 2))
    assert counted(a) == uncounted(a) == 3.0
    assert "NRT_incref" in _llvm(counted) or "NRT_decref" in _llvm(counted)  # the check can see counting
    assert "NRT_incref" not in _llvm(uncounted) and "NRT_decref" not in _llvm(uncounted)
    assert KERNEL_OPTIONS["_nrt"] is False
    for kernel in (playback_job.advance_kernel, playback_job.seek_kernel, playback_job.sample_kernel):
        assert kernel.targetoptions.get("_nrt") is False, kernel.__name__


@pytest.mark.parametrize("name", CACHED_CALLERS)
def test_each_cached_kernel_records_the_sources_it_compiles_in(name):
    module = importlib.import_module(name)
    digest = sources_digest(module.INLINES)
    assert digest == module.INLINES_DIGEST, (
        f"{name}: a module it compiles into Numba's cache changed; set INLINES_DIGEST = {digest!r} there "
        "(that edit is what makes Numba compile the kernel again)"
    )
