"""loligo: the BitSquid engine's low-level animation system in Python.

Import clips (BVH, glTF, ACL), compress them with an error bound, evaluate poses fast; plus the engine
parts around it: SJSON, two-way binary serialization, jobs, profiler.
"""

from loligo.errors import CompressionError, FormatError, LoligoError

__version__ = "0.1.0"

# Imported on first use, so that `import loligo` stays light (NumPy and Numba load only when needed).
_LAZY = {
    "Clip": "loligo.anim",
    "Skeleton": "loligo.anim",
    "measure_error": "loligo.anim",
    "load_clip": "loligo.io",
    "load_clips": "loligo.io",
    "save_clip": "loligo.io",
    "compress": "loligo.anim.offline",
    "CompressedClip": "loligo.anim.runtime",
    "Playback": "loligo.anim.runtime.playback",
    "BatchPlayer": "loligo.anim.runtime.batch",
    "sample_many": "loligo.anim.runtime.batch",
    "JobSystem": "loligo.jobs",
    "World": "loligo.engine",
}

__all__ = ["CompressionError", "FormatError", "LoligoError", "__version__", *_LAZY]


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'loligo' has no attribute {name!r}")
