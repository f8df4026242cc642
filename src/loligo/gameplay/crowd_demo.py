"""``loligo demo --gameplay``: the pickup scene runs beside the animated crowd, on the world's job system, every
frame before the animation player; its figures join the demo's table."""

from __future__ import annotations

from collections.abc import Callable
from enum import StrEnum

import numpy as np

from loligo.engine.world import World
from loligo.gameplay.scene import GAME, PickupScene, SceneFrame

ITEM_SIZE = 0.3  # metres: the rendered cube of an item


class GameplayHandlers(StrEnum):
    """The languages the demo's handlers come in."""

    numba = "numba"
    lua = "lua"


class GameplayDemo:
    """Pass :meth:`attach` as ``run_crowd(systems=...)``; :meth:`summary` afterwards."""

    def __init__(self, characters: int, handlers: str = "numba", seed: int = 0) -> None:
        self.characters = characters
        self.handlers = handlers
        self.seed = seed
        self.frames: list[SceneFrame] = []
        self.scene: PickupScene | None = None

    def attach(self, world: World) -> Callable[[float], None]:
        self.scene = PickupScene(self.characters, world.jobs, self.handlers, seed=self.seed, recorder=world.recorder)
        return lambda dt: self.frames.append(self.scene.frame(dt))

    def item_centres(self, size: float = ITEM_SIZE) -> np.ndarray:
        """World centres ``(n, 3)`` of the items still on the ground (the scene's x, y on the world's x, z), for
        cubes ``size`` metres wide resting on the ground (:meth:`loligo.render.Renderer.set_props`)."""
        if self.scene is None:
            return np.zeros((0, 3))
        c, items = self.scene.entities.components, self.scene.item_slots
        xy = c["position"][items[c["active"][items] > 0.0]]
        return np.stack([xy[:, 0], np.full(len(xy), size / 2), xy[:, 1]], axis=1)

    def summary(self) -> dict:
        """``gameplay_ms_median`` / ``_p95`` (the scene's whole frame), ``events_median``, ``islands_median``,
        ``largest_share_median``, ``efficiency_median`` (None with no frame), ``pickups``, ``effects``,
        ``sounds`` and ``handlers``."""
        frames = self.frames
        log = self.scene.gameplay.log if self.scene else None
        keys = ("gameplay_ms_median", "gameplay_ms_p95", "events_median", "islands_median", "largest_share_median",
                "efficiency_median")  # fmt: skip
        summary: dict = dict.fromkeys(keys)
        if frames:
            ms = np.array([f.seconds for f in frames]) * 1000.0
            values = (np.median(ms), np.percentile(ms, 95), np.median([f.stats.events for f in frames]),
                      np.median([f.stats.islands for f in frames]),
                      np.median([f.stats.largest_share for f in frames]),
                      np.median([f.stats.efficiency for f in frames]))  # fmt: skip
            summary = {k: float(v) for k, v in zip(keys, values, strict=True)}
        summary["pickups"] = int(self.scene.entities.components["score"][GAME]) if self.scene else 0
        summary["effects"] = len(log.all_effects()) if log else 0
        summary["sounds"] = len(log.all_sounds()) if log else 0
        summary["handlers"] = self.handlers
        return summary


def table_rows(summary: dict) -> list[tuple[str, str]]:
    """The demo table's gameplay rows."""
    if summary["gameplay_ms_median"] is None:
        return [("gameplay", "no frames")]
    return [
        (f"gameplay_ms, median ({summary['handlers']} handlers)", f"{summary['gameplay_ms_median']:.3f} ms"),
        ("gameplay_ms, p95", f"{summary['gameplay_ms_p95']:.3f} ms"),
        ("gameplay events per frame, median", f"{summary['events_median']:.0f}"),
        ("islands per frame, median", f"{summary['islands_median']:.0f}"),
        ("largest island's share of events, median", f"{summary['largest_share_median']:.3f}"),
        ("gameplay parallel efficiency, median", f"{summary['efficiency_median']:.2f}"),
        ("pickups (score), effects, sounds", f"{summary['pickups']}, {summary['effects']}, {summary['sounds']}"),
    ]
