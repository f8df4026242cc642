"""The RenderContext: a package stream of render commands in NumPy structured arrays, one per gather job.

A context holds three growing arrays and never a Python object per command:

- ``commands`` (``COMMAND``): a 64-bit sort key, a kind (``DRAW`` or ``STATE``) and the payload: for a draw
  the mesh, the material and a range ``first .. first + count`` of the context's instance rows; for a state
  command the row of its state record.
- ``instances`` (``float32 (n, INSTANCE_FLOATS)``): per instance its shape (a row of the frame's shape table:
  the 3x4 object matrix of a bone box, say), the bone row its skinning reads (negative ``-1 - row`` for a row of
  the skin palette instead of the scene graph's world matrices) and its colour packed as ``r << 16 | g << 8 |
  b`` (8 bits each). Integers as float32 are exact below 2**24; 16 bytes an instance keep the copies small.
- ``states`` (``STATE``): render target, viewport, clear colour and flags, camera constants.

Appending many draws is one call with arrays; each append is a slice assignment.
"""

from __future__ import annotations

import numpy as np

DRAW, STATE = 0, 1

COMMAND = np.dtype(
    [
        ("key", "<u8"),
        ("kind", "u1"),
        ("context", "<u2"),  # the context that recorded it: where its instance rows live
        ("mesh", "<i2"),
        ("material", "<i2"),
        ("state", "<i4"),
        ("first", "<i4"),
        ("count", "<i4"),
    ],
    align=True,  # kernels write the columns in place: Numba needs them aligned
)

STATE_RECORD = np.dtype(
    [
        ("target", "<i4"),  # 0: the back-end's frame buffer
        ("viewport", "<i4", (4,)),  # x, y, width, height in pixels
        ("clear", "<f4", (4,)),  # RGBA
        ("clear_flags", "u1"),  # CLEAR_COLOR | CLEAR_DEPTH
        ("view_proj", "<f4", (4, 4)),  # clip = view_proj @ world (row-major)
        ("eye", "<f4", (3,)),  # camera position, metres
        ("light", "<f4", (3,)),  # unit direction towards the light
        ("fog_distance", "<f4"),  # metres from the eye where the fog reaches the clear colour
    ]
)
CLEAR_COLOR, CLEAR_DEPTH = 1, 2

INSTANCE_FLOATS = 4  # shape row, bone row, packed colour, unused: one RGBA texel on the GPU
SHAPE, BONE, COLOR = range(3)  # the columns of an instance row


class RenderContext:
    """One stream of commands with its instance rows and state records; ``index`` is its place among the
    frame's contexts (stored in each command so the merged stream knows where the instances are)."""

    def __init__(self, index: int = 0, capacity: int = 256) -> None:
        self.index = index
        self._commands = np.zeros(capacity, COMMAND)
        self._instances = np.zeros((capacity, INSTANCE_FLOATS), np.float32)
        self._states = np.zeros(4, STATE_RECORD)
        self.num_commands = self.num_instances = self.num_states = 0

    @property
    def commands(self) -> np.ndarray:
        return self._commands[: self.num_commands]

    @property
    def instances(self) -> np.ndarray:
        return self._instances[: self.num_instances]

    @property
    def states(self) -> np.ndarray:
        return self._states[: self.num_states]

    def reset(self) -> None:
        """Empty the context, keeping its memory for the next frame."""
        self.num_commands = self.num_instances = self.num_states = 0

    def reserve_instances(self, n: int) -> np.ndarray:
        """``n`` new instance rows (to be filled by the caller, e.g. a kernel) and the index of the first."""
        self._instances = _grown(self._instances, self.num_instances + n)
        first = self.num_instances
        self.num_instances += n
        return self._instances[first : first + n]

    def open_draws(self, commands: int, instances: int) -> tuple[np.ndarray, np.ndarray]:
        """Room for up to ``commands`` draws and ``instances`` instance rows, for a kernel to fill; then
        :meth:`close_draws` keeps the first ones it wrote."""
        self._commands = _grown(self._commands, self.num_commands + commands)
        self._instances = _grown(self._instances, self.num_instances + instances)
        cmd = self._commands[self.num_commands : self.num_commands + commands]
        cmd["kind"], cmd["context"], cmd["state"] = DRAW, self.index, -1
        return cmd, self._instances[self.num_instances : self.num_instances + instances]

    def close_draws(self, commands: int, instances: int) -> None:
        """Keep the first ``commands`` draws and ``instances`` rows of the room :meth:`open_draws` gave."""
        self.num_commands += commands
        self.num_instances += instances

    def draws(
        self, keys: np.ndarray, mesh: np.ndarray | int, material: np.ndarray | int, first: np.ndarray, count: np.ndarray
    ) -> None:
        """Append draws (arrays of equal length, or scalars for all): ``first``/``count`` index this context's
        instance rows."""
        n = len(keys)
        cmd = self._append(n)
        cmd["key"], cmd["kind"], cmd["mesh"], cmd["material"] = keys, DRAW, mesh, material
        cmd["state"], cmd["first"], cmd["count"] = -1, first, count
        if n and (np.max(np.asarray(first) + np.asarray(count)) > self.num_instances or np.min(first) < 0):
            raise ValueError("a draw's instance range is outside the context's instance rows")

    def state(self, key: int, record: np.void | np.ndarray) -> int:
        """Append a state command with its record (a ``STATE_RECORD``); returns the record's row."""
        self._states = _grown(self._states, self.num_states + 1)
        row = self.num_states
        self._states[row] = record
        self.num_states += 1
        cmd = self._append(1)
        cmd["key"], cmd["kind"], cmd["state"], cmd["mesh"], cmd["material"] = key, STATE, row, -1, -1
        return row

    def _append(self, n: int) -> np.ndarray:
        self._commands = _grown(self._commands, self.num_commands + n)
        cmd = self._commands[self.num_commands : self.num_commands + n]
        self.num_commands += n
        cmd["context"] = self.index
        cmd["first"] = cmd["count"] = 0
        return cmd


def _grown(array: np.ndarray, needed: int) -> np.ndarray:
    """``array``, or a copy at least twice as long when it holds fewer than ``needed`` rows."""
    if needed <= len(array):
        return array
    out = np.zeros((max(needed, 2 * len(array)), *array.shape[1:]), array.dtype)
    out[: len(array)] = array
    return out
