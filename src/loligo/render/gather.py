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
from loligo.render.sort_key import SortKeyLayout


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
def gather_units(
    world: np.ndarray, unit_centre: np.ndarray, unit_radius: np.ndarray, unit_model: np.ndarray,
    unit_offsets: np.ndarray, unit_skin: np.ndarray, unit_color: np.ndarray, planes: np.ndarray,
    view: np.ndarray, key_bits: np.ndarray, skinned: np.ndarray, translucent: np.ndarray, shape_start: np.ndarray,
    shape_bones: np.ndarray, mesh: np.ndarray, material: np.ndarray, lo: int, hi: int, first_row: int,
    visible: np.ndarray, keys: np.ndarray, meshes: np.ndarray, materials: np.ndarray, firsts: np.ndarray,
    counts: np.ndarray, rows: np.ndarray,
) -> int:  # fmt: skip
    """Cull units ``lo .. hi`` against the frustum ``planes (6, 4)`` (bounding spheres on bone rows
    ``unit_centre`` with ``unit_radius``) and, for each visible unit, write its index to ``visible``, its draw
    (sort key, its model's ``mesh`` and ``material``, its instance range from ``first_row``) to ``keys``,
    ``meshes``, ``materials``, ``firsts`` and ``counts``, and its instance rows (shape row, bone row, packed
    colour) to ``rows``. Returns how many units are visible.

    ``view``: eye (3), forward (3), near, far, the depth field's largest value. ``key_bits``: the key of an
    opaque and of a translucent draw without depth and material, then the depth and material shifts. The
    depth is quantized as :func:`loligo.render.sort_key.encode_depth` does.
    """
    n, row = 0, 0
    near, far, top = view[6], view[7], np.uint64(view[8])
    for u in range(lo, hi):
        b = unit_centre[u]
        x, y, z = np.float64(world[b, 0, 3]), np.float64(world[b, 1, 3]), np.float64(world[b, 2, 3])
        inside = True
        for k in range(6):
            if planes[k, 0] * x + planes[k, 1] * y + planes[k, 2] * z + planes[k, 3] < -unit_radius[u]:
                inside = False
                break
        if not inside:
            continue
        m = unit_model[u]
        distance = (x - view[0]) * view[3] + (y - view[1]) * view[4] + (z - view[2]) * view[5]
        t = (min(max(distance, near), far) - near) / (far - near)
        depth = min(np.uint64(t * view[8] + 0.5), top)
        if translucent[m]:
            depth = top - depth
        base = key_bits[1] if translucent[m] else key_bits[0]
        keys[n] = base | (depth << key_bits[2]) | (np.uint64(material[m]) << key_bits[3])
        meshes[n], materials[n] = mesh[m], material[m]
        visible[n] = u
        firsts[n] = first_row + row
        counts[n] = shape_start[m + 1] - shape_start[m]
        for s in range(shape_start[m], shape_start[m + 1]):
            rows[row, 0] = s
            rows[row, 1] = -1.0 - (unit_skin[u] + shape_bones[s]) if skinned[m] else unit_offsets[u] + shape_bones[s]
            rows[row, 2] = unit_color[u]
            rows[row, 3] = 0.0
            row += 1
        n += 1
    return n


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
    unit_radius: np.ndarray  # (units,) metres
    shape_prefix: np.ndarray  # (units + 1,) instance rows of the units before each
    table: ModelTable
    planes: np.ndarray  # (6, 4) the view frustum
    view: np.ndarray  # eye, forward, near, far, the depth field's largest value
    key_bits: np.ndarray  # uint64: opaque and translucent keys without depth and material, the two shifts
    any_skinned: bool
    skin: np.ndarray  # the frame's skin palette, written by the jobs (each its units' rows)

    @classmethod
    def of(cls, world: np.ndarray, unit_offsets: np.ndarray, unit_model: np.ndarray, unit_skin: np.ndarray,
           unit_color: np.ndarray, unit_centre: np.ndarray, table: ModelTable, camera: Camera,
           layout: SortKeyLayout, skin: np.ndarray, viewport: int = 0) -> GatherInput:  # fmt: skip
        """The frame's gather input: the per-unit tables and what the camera and the layout fix."""
        shapes = np.concatenate([[0], np.cumsum(np.diff(table.shape_start)[unit_model])]).astype(np.int64)
        top = (1 << layout.bits("depth")) - 1
        view = np.array([*camera.eye, *camera.forward, camera.near, camera.far, top], np.float64)
        opaque = layout.pack(viewport=viewport, layer=layout.layer("opaque"))
        translucent = layout.pack(viewport=viewport, layer=layout.layer("translucent"), translucent=1)
        key_bits = np.array([opaque, translucent, layout.shift("depth"), layout.shift("material")], np.uint64)
        return cls(world, unit_offsets, unit_model, unit_skin, unit_color, unit_centre, table.radius[unit_model],
                   shapes, table, camera.frustum_planes(), view, key_bits, bool(table.skinned.any()), skin)  # fmt: skip


def gather(job: GatherInput, context: RenderContext, lo: int, hi: int) -> int:
    """Cull units ``lo .. hi`` and append one draw per visible unit to ``context``; returns the visible count."""
    t = job.table
    cmd, rows = context.open_draws(hi - lo, int(job.shape_prefix[hi] - job.shape_prefix[lo]))
    visible = np.empty(hi - lo, np.int64)
    n = gather_units(job.world, job.unit_centre, job.unit_radius, job.unit_model, job.unit_offsets, job.unit_skin,
                     job.unit_color, job.planes, job.view, job.key_bits, t.skinned, t.translucent, t.shape_start,
                     t.shape_bones, t.mesh, t.material, lo, hi, context.num_instances, visible, cmd["key"],
                     cmd["mesh"], cmd["material"], cmd["first"], cmd["count"], rows)  # fmt: skip
    context.close_draws(n, int(cmd["count"][:n].sum()))
    if job.any_skinned:
        skin_palette(job.world, visible[:n], job.unit_model, job.unit_offsets, job.unit_skin, t.skinned,
                     t.joint_start, t.joint_bones, t.inverse_binds, job.skin)  # fmt: skip
    return n
