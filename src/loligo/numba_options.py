"""How the library's hot Numba kernels are compiled, and what keeps their on-disk cache honest.

- :data:`KERNEL_OPTIONS`: ``nogil`` (threads of the job system run disjoint ranges at once), the on-disk cache,
  NumPy's error model (no division checks), and no reference counting. ``_nrt=False`` is a private Numba flag
  (there is no public one): a kernel compiled with it increments and decrements no reference counts, which
  takes a call of the playback kernel from about 500 to about 300 ns per block. It is only correct for code that
  allocates nothing, so only kernels that write into arrays their caller holds use these options; a test fails
  if a Numba upgrade stops honouring the flag.
- Numba's cache keys a compiled function by its own file: a function it calls or inlines from another module is
  compiled into the cached code, and a change there would go unseen. Each module with such a kernel names the
  modules it compiles in (``INLINES``) and records :func:`sources_digest` of them (``INLINES_DIGEST``); editing
  one of them changes the digest, a test asks for the new value, and writing it changes the kernel's own file,
  which is what Numba looks at.
"""

from __future__ import annotations

import hashlib
import importlib.util
from collections.abc import Iterable

NO_REFERENCE_COUNTING = {"_nrt": False}
KERNEL_OPTIONS = {"nogil": True, "cache": True, "error_model": "numpy", **NO_REFERENCE_COUNTING}


def sources_digest(modules: Iterable[str]) -> str:
    """A short SHA-256 of the source files of ``modules`` (dotted names), in the order given."""
    h = hashlib.sha256()
    for name in modules:
        spec = importlib.util.find_spec(name)
        if spec is None or spec.origin is None:
            raise ValueError(f"no source file for module {name!r}")
        with open(spec.origin, "rb") as f:
            h.update(f.read())
    return h.hexdigest()[:16]
