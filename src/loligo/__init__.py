"""loligo: the BitSquid engine's low-level animation system in Python.

Import clips (BVH, glTF, ACL), compress them with an error bound, evaluate poses fast; plus the engine
parts around it: SJSON, two-way binary serialization, jobs, profiler.
"""

from loligo.errors import CompressionError, FormatError, LoligoError

__version__ = "0.1.0"

__all__ = ["CompressionError", "FormatError", "LoligoError", "__version__"]
