"""The parallel renderer: render contexts, 64-bit sort keys, merge-n-sort, parallel display-list building and
back-ends (``null``, ``gl``). See docs/render.md."""

from loligo.render.backends import BACKENDS, Backend, make_backend
from loligo.render.camera import Camera, framing
from loligo.render.context import COMMAND, DRAW, STATE, STATE_RECORD, RenderContext
from loligo.render.display_list import OP, DisplayList, build_display_list
from loligo.render.merge_sort import merge_sort
from loligo.render.models import Geometry, Model, bone_boxes
from loligo.render.renderer import PASSES, Renderer, RenderTimes, Scene
from loligo.render.sort_key import DEFAULT_LAYOUT, SortKeyLayout, encode_depth

__all__ = [
    "BACKENDS",
    "COMMAND",
    "DEFAULT_LAYOUT",
    "DRAW",
    "OP",
    "PASSES",
    "STATE",
    "STATE_RECORD",
    "Backend",
    "Camera",
    "DisplayList",
    "Geometry",
    "Model",
    "RenderContext",
    "RenderTimes",
    "Renderer",
    "Scene",
    "SortKeyLayout",
    "bone_boxes",
    "build_display_list",
    "encode_depth",
    "framing",
    "make_backend",
    "merge_sort",
]
