"""The engine's script interface, declared once: modules of functions with typed arguments and results.

Every binding (``lua_binding``, ``python_binding``) and the API reference (``reference``) are generated from
:data:`MODULES`; nothing here knows a language. A function names the method of :class:`~loligo.script.engine.
ScriptEngine` that implements it (``impl``) or, for ``Buffer`` constructors, is built by each binding natively.

Types cross as the binding allows without a heap object per call: a ``Vector3`` is three numbers (x, y, z)
and a ``Quaternion`` four (x, y, z, w), as arguments and as results (several values on the Lua stack, a tuple
in Python); a ``Unit`` is a handle (a number packing a slot index and its generation); a ``Buffer`` is a flat
array of float64 (a LuaJIT FFI ``double*`` in Lua, a NumPy array in Python) for bulk data.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Type:
    """A script type: ``name`` as the reference writes it, ``width`` numbers it spreads over (vectors)."""

    name: str
    doc: str
    width: int = 1


NUMBER = Type("number", "a number")
INTEGER = Type("integer", "a whole number")
BOOLEAN = Type("boolean", "true or false")
STRING = Type("string", "a text")
UNIT = Type("Unit", "a unit handle")
ANY_UNIT = Type("Unit?", "a unit handle, alive or stale")
BUFFER = Type("Buffer", "a float64 buffer")
VECTOR3 = Type("Vector3", "x, y, z", 3)
QUATERNION = Type("Quaternion", "x, y, z, w", 4)
TYPES = (NUMBER, INTEGER, BOOLEAN, STRING, UNIT, ANY_UNIT, BUFFER, VECTOR3, QUATERNION)


@dataclass(frozen=True)
class Param:
    name: str
    type: Type


@dataclass(frozen=True)
class Function:
    """``module.name(params...) -> returns``; ``impl``: the engine method, None for a binding's native one.

    A ``field`` function reads (one Unit parameter) or writes (a Unit and a value) a unit's numbers in the
    engine's array of that name (``array("d")``, a value's width per slot) with no engine method: each binding
    generates the access itself (the Lua one through the FFI, never leaving LuaJIT)."""

    module: str
    name: str
    params: tuple[Param, ...]
    returns: tuple[Type, ...]
    doc: str
    impl: str | None
    field: str | None = None

    @property
    def native(self) -> bool:
        """Made by each binding in its own terms (a buffer constructor): neither an engine method nor a field."""
        return self.impl is None and self.field is None

    @property
    def qualified(self) -> str:
        return f"{self.module}.{self.name}"


@dataclass(frozen=True)
class Module:
    name: str
    doc: str
    functions: tuple[Function, ...]


def _fn(
    module: str, name: str, params: str, returns: str, doc: str, impl: str | None = "", field: str | None = None
) -> Function:
    """A function from ``"unit: Unit, x: number"`` and ``"Vector3, number"``; ``impl`` defaults to
    ``module_name`` in snake case (``World.spawn`` -> ``world_spawn``)."""
    by_name = {t.name: t for t in TYPES}
    plist = tuple(Param(p.split(":")[0].strip(), by_name[p.split(":")[1].strip()]) for p in params.split(",") if p)
    rlist = tuple(by_name[r.strip()] for r in returns.split(",") if r)
    default = f"{_snake(module)}_{name}"
    if field:
        return Function(module, name, plist, rlist, doc, None, field)
    return Function(module, name, plist, rlist, doc, default if impl == "" else impl)


def _snake(name: str) -> str:
    return "".join(f"_{c.lower()}" if c.isupper() and i else c.lower() for i, c in enumerate(name))


MODULES = (
    Module("World", "The world: units, clips, time, random numbers and bulk access to every unit.", (
        _fn("World", "spawn", "clip: integer, position: Vector3, heading: number", "Unit",
            "Add a unit playing clip `clip` (0-based) from its start at speed 1, looping, at `position` (metres), "
            "turned `heading` radians about +Y."),
        _fn("World", "destroy", "unit: Unit", "",
            "Remove the unit; its handle becomes stale (any later use is an error naming the function)."),
        _fn("World", "unit_count", "", "integer", "Units alive."),
        _fn("World", "slot_count", "", "integer",
            "Slots in use (the highest slot index + 1): the length of bulk arrays, 3 numbers per slot."),
        _fn("World", "clip_count", "", "integer", "Clips the world plays."),
        _fn("World", "clip_name", "clip: integer", "string", "The clip's name (its file name without extension)."),
        _fn("World", "clip_duration", "clip: integer", "number", "The clip's length in seconds."),
        _fn("World", "time", "", "number", "Seconds of game time since the first frame."),
        _fn("World", "frame", "", "integer", "Frames run so far."),
        _fn("World", "random", "", "number",
            "A number in [0, 1) from the world's seeded generator: the same sequence in every binding."),
        _fn("World", "setting", "name: string, default: number", "number",
            "The number given as `loligo run --set name=value`, else `default`."),
        _fn("World", "nop", "", "", "Does nothing: the cost of one call into the engine."),
        _fn("World", "buffer", "size: integer", "Buffer",
            "A new buffer of `size` float64 zeros (Lua: an FFI `double*`, 0-based, unchecked bounds; Python: a NumPy "
            "array).",
            impl=None),
        _fn("World", "get_positions", "buffer: Buffer", "integer",
            "Write every slot's position into `buffer` (x, y, z at 3 * slot; dead slots 0) and return the slot count."),
        _fn("World", "set_positions", "buffer: Buffer, count: integer", "",
            "Set the positions of slots 0 .. count - 1 from `buffer` (x, y, z at 3 * slot; dead slots ignored)."),
        _fn("World", "get_headings", "buffer: Buffer", "integer",
            "Write every slot's heading into `buffer` (at slot; dead slots 0) and return the slot count."),
        _fn("World", "set_headings", "buffer: Buffer, count: integer", "",
            "Set the headings of slots 0 .. count - 1 from `buffer` (dead slots ignored)."),
    )),
    Module("Unit", "One unit (a character): where it is and which way it faces.", (
        _fn("Unit", "alive", "unit: Unit?", "boolean", "Whether the handle still names a unit (never an error)."),
        _fn("Unit", "slot", "unit: Unit", "integer", "The unit's slot: its place in bulk arrays."),
        _fn("Unit", "position", "unit: Unit", "Vector3", "Position in metres.", field="_pos"),
        _fn("Unit", "set_position", "unit: Unit, position: Vector3", "", "Move the unit (metres).", field="_pos"),
        _fn("Unit", "heading", "unit: Unit", "number", "Radians about +Y (0 faces +Z).", field="_head"),
        _fn("Unit", "set_heading", "unit: Unit, heading: number", "", "Turn the unit (radians about +Y).",
            field="_head"),
        _fn("Unit", "rotation", "unit: Unit", "Quaternion", "The unit's rotation (its heading about +Y)."),
        _fn("Unit", "bone_count", "unit: Unit", "integer", "Bones of the clip the unit plays."),
        _fn("Unit", "bone_position", "unit: Unit, bone: integer", "Vector3",
            "World position of bone `bone` (0-based) after the last frame (the unit's position before its first)."),
    )),
    Module("AnimationPlayer", "The clip each unit plays, where in it, and how fast.", (
        _fn("AnimationPlayer", "play", "unit: Unit, clip: integer, time: number", "",
            "Switch the unit to clip `clip` from `time` seconds (takes effect at the next frame)."),
        _fn("AnimationPlayer", "clip", "unit: Unit", "integer", "The clip the unit plays."),
        _fn("AnimationPlayer", "time", "unit: Unit", "number", "Seconds into its clip."),
        _fn("AnimationPlayer", "speed", "unit: Unit", "number", "Playback speed (1: real time)."),
        _fn("AnimationPlayer", "set_speed", "unit: Unit, speed: number", "", "Set the playback speed."),
    )),
    Module("Vector3", "Vector maths on three numbers (no vector object is made).", (
        _fn("Vector3", "length", "v: Vector3", "number", "Euclidean length."),
        _fn("Vector3", "distance", "a: Vector3, b: Vector3", "number", "Distance between two points."),
        _fn("Vector3", "normalize", "v: Vector3", "Vector3", "`v` scaled to length 1 (zero stays zero)."),
        _fn("Vector3", "cross", "a: Vector3, b: Vector3", "Vector3", "Cross product."),
        _fn("Vector3", "dot", "a: Vector3, b: Vector3", "number", "Dot product."),
    )),
    Module("Quaternion", "Rotations as four numbers x, y, z, w.", (
        _fn("Quaternion", "from_axis_angle", "axis: Vector3, angle: number", "Quaternion",
            "The rotation of `angle` radians about `axis` (normalised first)."),
        _fn("Quaternion", "multiply", "a: Quaternion, b: Quaternion", "Quaternion", "`a` after `b`."),
        _fn("Quaternion", "rotate", "q: Quaternion, v: Vector3", "Vector3", "`v` rotated by `q`."),
    )),
    Module("Profiler", "Scopes and counters in the thread profiler (`loligo run --profile trace.json`).", (
        _fn("Profiler", "begin_scope", "name: string", "", "Open a scope on this thread; close it with `end_scope`."),
        _fn("Profiler", "end_scope", "", "", "Close the innermost scope the script opened."),
        _fn("Profiler", "counter", "name: string, value: number", "", "Record a counter for this frame."),
    )),
    Module("Render", "The renderer's view of the world (`loligo run --render null|gl`); without one these do nothing.", (
        _fn("Render", "set_camera", "eye: Vector3, target: Vector3", "",
            "Look from `eye` at `target` (metres); by default the camera frames the units of the first frame."),
        _fn("Render", "draw_count", "", "integer", "Draw calls of the last frame drawn (0 without a renderer)."),
    )),
    Module("Events", "Events between frames: sent now, delivered to `on_event` at the start of the next frame.", (
        _fn("Events", "send", "name: string, unit: Unit, value: number", "",
            "Queue an event; each is delivered once, in the order sent, as a table (Lua) or an "
            "`Event` (Python) with fields `name`, `unit`, `value`."),
        _fn("Events", "pending", "", "integer", "Events queued for the next frame."),
    )),
)  # fmt: skip


def functions() -> tuple[Function, ...]:
    """Every declared function, module by module."""
    return tuple(f for m in MODULES for f in m.functions)
