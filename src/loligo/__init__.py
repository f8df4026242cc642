"""loligo: the BitSquid engine's low-level animation system in Python.

Import clips (BVH, glTF, ACL), compress them with an error bound, evaluate poses fast; plus the engine
parts around it: SJSON, two-way binary serialization, jobs, profiler.
"""

from loligo.errors import CompressionError, FormatError, LoligoError

__version__ = "0.1.0"

__all__ = ["CompressedClip", "CompressionError", "FormatError", "LoligoError", "__version__", "compress"]

# Imported on first use, so that `import loligo` stays light (the compressor pulls in Numba).
_LAZY = {"compress": "loligo.anim.offline", "CompressedClip": "loligo.anim.runtime"}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'loligo' has no attribute {name!r}")
