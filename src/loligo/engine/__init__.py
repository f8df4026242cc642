"""The engine loop: a :class:`World` of units, the :class:`AnimationPlayer` and the :class:`SceneGraph`."""

from loligo.engine.animation_player import AnimationPlayer
from loligo.engine.scene_graph import SceneGraph
from loligo.engine.world import FrameTimes, World

__all__ = ["AnimationPlayer", "FrameTimes", "SceneGraph", "World"]
