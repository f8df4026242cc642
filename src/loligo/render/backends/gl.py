"""The GL back-end: OpenGL 3.3 through moderngl on a headless EGL context (Mesa's llvmpipe where there is no
GPU), drawing into an off-screen frame buffer that :meth:`GLBackend.submit` reads back.

Each frame uploads three float textures (world matrices, skin palette, packed instances) and walks the
display list in order: a state op binds the target, viewport, clear and camera; a draw op is one instanced
draw of its mesh with its material's program, skipping program and blend changes when they repeat.
"""

from __future__ import annotations

import ctypes
import os
from time import perf_counter

import numpy as np

from loligo.errors import LoligoError
from loligo.render.backends.shaders import PROGRAMS, ROWS_PER_LINE
from loligo.render.context import CLEAR_COLOR, CLEAR_DEPTH, DRAW
from loligo.render.display_list import DisplayList
from loligo.render.models import MATERIALS, Geometry

# The shared libraries EGL rendering needs and the Debian packages that ship them; LOLIGO_LIBEGL and
# LOLIGO_LIBGL name other libraries (a system that calls them differently).
LIBRARIES = {"LOLIGO_LIBEGL": ("libEGL.so.1", "libegl1"), "LOLIGO_LIBGL": ("libGL.so.1", "libgl1")}
DRIVER_PACKAGES = "libegl-mesa0 libgl1-mesa-dri libgbm1"


def gl_unavailable(detail: str, packages: str) -> LoligoError:
    return LoligoError(
        f"OpenGL is not available ({detail}): install the Debian package(s) {packages} "
        "(`make test` and `make demo` install them), or use --backend null"
    )


def create_context():  # -> moderngl.Context (imported only when GL is used)
    """A headless moderngl context on EGL; a :class:`LoligoError` naming the missing package otherwise."""
    try:
        import moderngl
    except ImportError:
        raise gl_unavailable("the Python package moderngl is missing", "(none: pip install moderngl)") from None
    names = {}
    for variable, (default, package) in LIBRARIES.items():
        name = os.environ.get(variable) or default
        try:
            ctypes.CDLL(name)
        except OSError:
            raise gl_unavailable(f"cannot load {name}", package) from None
        names[variable] = name
    try:
        return moderngl.create_context(
            standalone=True, backend="egl", libegl=names["LOLIGO_LIBEGL"], libgl=names["LOLIGO_LIBGL"], require=330
        )
    except Exception as exc:  # moderngl raises plain Exception for every EGL failure
        raise gl_unavailable(f"no EGL display or driver: {exc}", DRIVER_PACKAGES) from None


class GLBackend:
    """Draws ``size`` (width, height) pixels with ``samples``-times multisampling (0: none); :meth:`submit`
    returns the frame as ``(height, width, 3)`` uint8, top row first."""

    def __init__(self, size: tuple[int, int], samples: int = 0) -> None:
        import moderngl

        self.mgl = moderngl
        self.size = size
        self.ctx = create_context()
        ctx = self.ctx
        self.programs = {name: ctx.program(vertex_shader=v, fragment_shader=f) for name, (v, f) in PROGRAMS.items()}
        self.target = ctx.simple_framebuffer(size, components=4)
        self.resolve = samples > 0  # multisampled drawing, resolved into ``target`` before reading
        self.draw_target = (
            ctx.framebuffer(ctx.renderbuffer(size, 4, samples=samples), ctx.depth_renderbuffer(size, samples=samples))
            if self.resolve
            else self.target
        )
        self.textures: dict[str, moderngl.Texture] = {}
        self.vaos: dict[tuple[int, str], moderngl.VertexArray] = {}
        self.counts: dict[int, int] = {}
        self.last_finish_seconds = 0.0

    def upload_meshes(self, meshes: dict[int, Geometry]) -> None:
        ctx = self.ctx
        for mesh, g in meshes.items():
            buffers = [
                (ctx.buffer(np.ascontiguousarray(g.positions, "f4")), "3f", "in_position"),
                (ctx.buffer(np.ascontiguousarray(g.normals, "f4")), "3f", "in_normal"),
                (ctx.buffer(np.ascontiguousarray(g.joints, "i4")), "4i", "in_joints"),
                (ctx.buffer(np.ascontiguousarray(g.weights, "f4")), "4f", "in_weights"),
            ]
            index = ctx.buffer(np.ascontiguousarray(g.indices, "u4"))
            for name, program in self.programs.items():
                used = [b for b in buffers if b[2] in program]
                self.vaos[mesh, name] = ctx.vertex_array(program, used, index_buffer=index, index_element_size=4)
            self.counts[mesh] = len(g.indices)

    def _upload(self, name: str, rows: np.ndarray, texels: int, unit: int) -> None:
        """``rows (n, texels * 4)`` float32 as a texture of ``ROWS_PER_LINE`` rows per texture row."""
        n = len(rows)
        width, height = ROWS_PER_LINE * texels, max(1, -(-n // ROWS_PER_LINE))
        tex = self.textures.get(name)
        if tex is None or tex.height < height:
            if tex is not None:
                tex.release()
            tex = self.ctx.texture((width, height), 4, dtype="f4")
            tex.filter = (self.mgl.NEAREST, self.mgl.NEAREST)
            self.textures[name] = tex
        full = n // ROWS_PER_LINE
        data = np.ascontiguousarray(rows, np.float32)
        if full:  # whole texture rows straight from the caller's array, then the last partial row
            tex.write(data[: full * ROWS_PER_LINE], viewport=(0, 0, width, full))
        if n > full * ROWS_PER_LINE:
            tex.write(data[full * ROWS_PER_LINE :], viewport=(0, full, (n - full * ROWS_PER_LINE) * texels, 1))
        tex.use(unit)

    def submit(self, display: DisplayList) -> np.ndarray:
        ctx, mgl = self.ctx, self.mgl
        self._upload("bones", display.bones.reshape(-1, 12), 3, 0)
        self._upload("skin", display.skin.reshape(-1, 12), 3, 1)
        self._upload("instances", display.instances, 1, 2)
        self._upload("shapes", display.shapes.reshape(-1, 12), 3, 3)
        self.draw_target.use()
        ctx.enable(mgl.DEPTH_TEST | mgl.CULL_FACE)
        current = None
        for op in display.ops:
            if op["kind"] != DRAW:
                self._state(display.states[op["state"]])
                current = None
                continue
            material = MATERIALS[op["material"] - 1]
            if material.name != current:
                program = self.programs[material.program]
                if "u_alpha" in program:
                    program["u_alpha"].value = 0.5 if material.translucent else 1.0
                (ctx.enable if material.translucent else ctx.disable)(mgl.BLEND)
                ctx.depth_mask = not material.translucent
                current = material.name
            program["u_first"].value = int(op["first"])
            self.vaos[int(op["mesh"]), material.program].render(mgl.TRIANGLES, vertices=self.counts[int(op["mesh"])],
                                                                instances=int(op["count"]))  # fmt: skip
        ctx.depth_mask = True
        began = perf_counter()
        if self.resolve:
            ctx.copy_framebuffer(self.target, self.draw_target)
        pixels = np.frombuffer(self.target.read(components=3), np.uint8)
        self.last_finish_seconds = perf_counter() - began
        return pixels.reshape(self.size[1], self.size[0], 3)[::-1].copy()

    def _state(self, state: np.void) -> None:
        x, y, w, h = (int(v) for v in state["viewport"])
        viewport = (x, self.size[1] - y - h, w, h)  # the record counts rows from the top, GL from the bottom
        self.draw_target.viewport = viewport
        if int(state["clear_flags"]) & (CLEAR_COLOR | CLEAR_DEPTH):
            self.draw_target.clear(*(float(c) for c in state["clear"]), depth=1.0, viewport=viewport)
        uniforms = {
            "u_view_proj": np.ascontiguousarray(state["view_proj"].T, np.float32).tobytes(),  # GL reads columns
            "u_bones": 0,
            "u_skin": 1,
            "u_instances": 2,
            "u_shapes": 3,
            "u_eye": tuple(float(v) for v in state["eye"]),
            "u_light": tuple(float(v) for v in state["light"]),
            "u_fog": tuple(float(c) ** 2.2 for c in state["clear"][:3]),  # the background, in linear light
            "u_fog_distance": float(state["fog_distance"]),
            "u_alpha": 1.0,
        }
        for program in self.programs.values():
            for name, value in uniforms.items():
                if name not in program:
                    continue
                if isinstance(value, bytes):
                    program[name].write(value)
                else:
                    program[name].value = value

    def close(self) -> None:
        self.ctx.release()
