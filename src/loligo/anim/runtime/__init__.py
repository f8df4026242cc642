"""The run-time half: the compiled clip (``.lanim``) and its decoding. Never imports the compressor."""

from loligo.anim.runtime.compressed_clip import CompressedClip

__all__ = ["CompressedClip"]
