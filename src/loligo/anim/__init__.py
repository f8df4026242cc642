"""Animation data: skeletons, uniformly sampled clips, scalar track sets, the error metric."""

from loligo.anim.clip import Clip, TrackKind, TrackTable
from loligo.anim.error import ErrorReport, measure_error
from loligo.anim.scalar_tracks import ScalarTrack, ScalarTrackSet
from loligo.anim.skeleton import Skeleton

__all__ = [
    "Clip",
    "ErrorReport",
    "ScalarTrack",
    "ScalarTrackSet",
    "Skeleton",
    "TrackKind",
    "TrackTable",
    "measure_error",
]
