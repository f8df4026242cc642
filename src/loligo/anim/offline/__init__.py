"""The compressor: classification, quantization, fitting, the error budget and packing into ``.lanim``."""

from loligo.anim.offline.compress import compress

__all__ = ["compress"]
