"""The run-time half: the compiled clip (``.lanim``) and its playback. Never imports the compressor.

``CompressedClip`` is the file; ``Playback`` plays one instance, ``BatchPlayer`` a crowd, ``sample_many`` one clip
at many times; all three run a ``PlaybackJob`` (``docs/runtime.md``, ``docs/architecture.md``).
"""

from loligo.anim.runtime.batch import BatchPlayer, sample_many
from loligo.anim.runtime.compressed_clip import CompressedClip
from loligo.anim.runtime.playback import Playback
from loligo.anim.runtime.playback_job import PlaybackJob

__all__ = ["BatchPlayer", "CompressedClip", "Playback", "PlaybackJob", "sample_many"]
