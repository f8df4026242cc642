"""Animation data: skeletons, uniformly sampled clips, the error metric."""

from loligo.anim.clip import Clip, TrackKind, TrackTable
from loligo.anim.skeleton import Skeleton

__all__ = ["Clip", "Skeleton", "TrackKind", "TrackTable"]
