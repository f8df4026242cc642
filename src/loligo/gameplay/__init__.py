"""Multithreaded gameplay (the seed post): events that name their entities, islands of entities joined by
events processed in parallel on the job system, global effects through queued commands (docs/gameplay.md)."""

from loligo.gameplay.dispatch import FrameStats, Gameplay
from loligo.gameplay.entities import Entities, EntityError
from loligo.gameplay.events import EventQueue, EventType
from loligo.gameplay.handlers import AccessError, HandlerError, NumbaHandler, PythonHandler
from loligo.gameplay.islands import IslandBuilder, Islands

__all__ = [
    "AccessError",
    "Entities",
    "EntityError",
    "EventQueue",
    "EventType",
    "FrameStats",
    "Gameplay",
    "HandlerError",
    "IslandBuilder",
    "Islands",
    "NumbaHandler",
    "PythonHandler",
]
