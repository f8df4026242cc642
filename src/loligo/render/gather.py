"""Batch gathering: each gather job culls a range of units against the view frustum and queues the draws of
the visible ones into its own RenderContext.

A unit's bounding sphere is centred on its first bone's world position (from the scene graph's matrices of
this frame) with its model's radius. The culling, the instance rows and the skin palette are Numba ``nogil``
kernels, so the jobs run in parallel; the keys and draw commands of a job are a few NumPy calls.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numba import njit

from loligo.render.camera import Camera
from loligo.render.context import RenderContext
from loligo.render.models import MATERIALS, Model
from loligo.render.sort_key import SortKeyLayout, encode_depth


@dataclass
class ModelTable:
    """The models of a scene flattened into arrays the kernels read (``m`` models, ``S`` shapes, ``J`` joints)."""

    mesh: np.ndarray  # (m,)
    material: np.ndarray  # (m,)
    translucent: np.ndarray  # (m,) bool
    radius: np.ndarray  # (m,) metres
    centre_bone: np.ndarray  # (m,) the bone (of a unit) its bounding sphere is centred on
    skinned: np.ndarray  # (m,) bool
    shape_start: np.ndarray  # (m + 1,)
    shape_bones: np.ndarray  # (S,)
    shapes: np.ndarray  # (S, 3, 4)
    joint_start: np.ndarray  # (m + 1,)
    joint_bones: np.ndarray  # (J,)
    inverse_binds: np.ndarray  # (J, 3, 4)

    @classmethod
    def of(cls, models: Sequence[Model]) -> ModelTable:
        def starts(sizes: list[int]) -> np.ndarray:
            return np.cumsum([0, *sizes]).astype(np.int64)

        def cat(arrays: list[np.ndarray], dtype: type, tail: tuple) -> np.ndarray:
            return (
                np.concatenate([np.asarray(a, dtype).reshape(-1, *tail) for a in arrays])
                if arrays
                else np.zeros((0, *tail), dtype)
            )

        return cls(
            np.array([m.mesh for m in models], np.int64),
            np.array([m.material for m in models], np.int64),
            np.array([MATERIALS[m.material - 1].translucent for m in models], bool),
            np.array([m.radius for m in models], np.float64),
            np.array([m.centre_bone for m in models], np.int64),
            np.array([m.skinned for m in models], bool),
            starts([len(m.shapes) for m in models]),
            cat([m.shape_bones for m in models], np.int64, ()),
            cat([m.shapes for m in models], np.float32, (3, 4)),
            starts([len(m.joint_bones) if m.skinned else 0 for m in models]),
            cat([m.joint_bones if m.skinned else np.zeros(0) for m in models], np.int64, ()),
            cat([m.inverse_binds if m.skinned else np.zeros((0, 3, 4)) for m in models], np.float32, (3, 4)),
        )


@njit(nogil=True, cache=True)
def cull_units(
    world: np.ndarray, centres: np.ndarray, radius: np.ndarray, planes: np.ndarray, lo: int, hi: int,
    visible: np.ndarray,
) -> int:  # fmt: skip
    """Units ``lo .. hi`` whose bounding sphere (centred on bone row ``centres[u]``, ``radius[u]`` metres)
    meets the frustum ``planes (6, 4)``, written to ``visible``; returns how many."""
    n = 0
    for u in range(lo, hi):
        b = centres[u]
        x, y, z, r = world[b, 0, 3], world[b, 1, 3], world[b, 2, 3], radius[u]
        inside = True
        for k in range(6):
            if planes[k, 0] * x + planes[k, 1] * y + planes[k, 2] * z + planes[k, 3] < -r:
                inside = False
                break
        if inside:
            visible[n] = u
            n += 1
    return n


@njit(nogil=True, cache=True)
def fill_instances(
    visible: np.ndarray, unit_model: np.ndarray, unit_offsets: np.ndarray, unit_skin: np.ndarray,
    unit_color: np.ndarray, skinned: np.ndarray, shape_start: np.ndarray, shape_bones: np.ndarray, out: np.ndarray,
) -> None:  # fmt: skip
    """Instance rows of the ``visible`` units, unit after unit, shape after shape: shape row, bone row (scene
    graph row, or ``-1 - row`` of the skin palette for a skinned model) and the unit's packed colour."""
    row = 0
    for v in range(len(visible)):
        u = visible[v]
        m = unit_model[u]
        for s in range(shape_start[m], shape_start[m + 1]):
            out[row, 0] = s
            out[row, 1] = -1.0 - (unit_skin[u] + shape_bones[s]) if skinned[m] else unit_offsets[u] + shape_bones[s]
            out[row, 2] = unit_color[u]
            out[row, 3] = 0.0
            row += 1


@njit(nogil=True, cache=True)
def skin_palette(
    world: np.ndarray, visible: np.ndarray, unit_model: np.ndarray, unit_offsets: np.ndarray,
    unit_skin: np.ndarray, skinned: np.ndarray, joint_start: np.ndarray, joint_bones: np.ndarray,
    inverse_binds: np.ndarray, palette: np.ndarray,
) -> None:  # fmt: skip
    """Skin palette rows of the visible skinned units: joint world matrix times its inverse bind matrix."""
    for v in range(len(visible)):
        u = visible[v]
        m = unit_model[u]
        if not skinned[m]:
            continue
        for j in range(joint_start[m], joint_start[m + 1]):
            w = world[unit_offsets[u] + joint_bones[j]]
            ib = inverse_binds[j]
            out = palette[unit_skin[u] + j - joint_start[m]]
            for r in range(3):
                for c in range(4):
                    out[r, c] = w[r, 0] * ib[0, c] + w[r, 1] * ib[1, c] + w[r, 2] * ib[2, c]
                out[r, 3] += w[r, 3]


def pack_colors(rgb: np.ndarray) -> np.ndarray:
    """Colours ``(n, 3)`` in 0..1 as the float32 instance column ``r << 16 | g << 8 | b`` (8 bits each)."""
    q = np.clip(np.rint(np.asarray(rgb, np.float64) * 255.0), 0, 255).astype(np.int64)
    return ((q[:, 0] << 16) | (q[:, 1] << 8) | q[:, 2]).astype(np.float32)


@dataclass
class GatherInput:
    """What every gather job of a frame reads: this frame's world matrices, the units and their models."""

    world: np.ndarray
    unit_offsets: np.ndarray
    unit_model: np.ndarray
    unit_skin: np.ndarray
    unit_color: np.ndarray  # (units,) packed colours (``pack_colors``)
    unit_centre: np.ndarray  # (units,) bone row of each unit's bounding sphere centre
    unit_radius: np.ndarray
    table: ModelTable
    camera: Camera
    layout: SortKeyLayout
    skin: np.ndarray  # the frame's skin palette, written by the jobs (each its units' rows)


def gather(job: GatherInput, context: RenderContext, lo: int, hi: int, viewport: int = 0) -> int:
    """Cull units ``lo .. hi`` and append one draw per visible unit to ``context``; returns the visible count."""
    t = job.table
    planes = job.camera.frustum_planes()
    visible = np.empty(hi - lo, np.int64)
    visible = visible[: cull_units(job.world, job.unit_centre, job.unit_radius, planes, lo, hi, visible)]
    if not len(visible):
        return 0
    models = job.unit_model[visible]
    counts = t.shape_start[models + 1] - t.shape_start[models]
    rows = context.reserve_instances(int(counts.sum()))
    fill_instances(visible, job.unit_model, job.unit_offsets, job.unit_skin, job.unit_color, t.skinned,
                   t.shape_start, t.shape_bones, rows)  # fmt: skip
    if t.skinned[models].any():
        skin_palette(job.world, visible, job.unit_model, job.unit_offsets, job.unit_skin, t.skinned, t.joint_start,
                     t.joint_bones, t.inverse_binds, job.skin)  # fmt: skip
    centres = job.world[job.unit_centre[visible], :, 3].astype(np.float64)
    distance = (centres - np.asarray(job.camera.eye)) @ job.camera.forward
    translucent = t.translucent[models]
    layer = np.where(translucent, job.layout.layer("translucent"), job.layout.layer("opaque"))
    keys = job.layout.pack(
        viewport=viewport,
        layer=layer,
        translucent=translucent,
        depth=encode_depth(distance, job.camera.near, job.camera.far, translucent, job.layout.bits("depth")),
        material=t.material[models],
    )
    first = (context.num_instances - len(rows)) + np.concatenate([[0], np.cumsum(counts)[:-1]])
    context.draws(keys, t.mesh[models], t.material[models], first, counts)
    return len(visible)
