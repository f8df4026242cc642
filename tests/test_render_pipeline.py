"""The platform-independent renderer: contexts, merge-n-sort against a stable sort of the concatenation, the
display list built in parallel against the serial build, frustum culling and the null back-end on a crowd."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from loligo.data import compiled_clips
from loligo.engine import World
from loligo.engine.crowd import populate
from loligo.jobs import JobSystem
from loligo.profiler import Recorder
from loligo.render import (
    DRAW,
    PASSES,
    STATE,
    STATE_RECORD,
    Camera,
    RenderContext,
    Renderer,
    build_display_list,
    framing,
    merge_sort,
)
from loligo.render.context import BONE, COMMAND, INSTANCE_FLOATS

SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


@pytest.fixture(scope="module")
def jobs() -> JobSystem:
    with JobSystem(2) as system:
        yield system


@st.composite
def contexts(draw: st.DrawFn) -> list[RenderContext]:
    """1 to 6 contexts of random draws (few distinct keys, so ties are common) and state commands."""
    out = []
    for index in range(draw(st.integers(1, 6))):
        ctx = RenderContext(index, capacity=1)
        for _ in range(draw(st.integers(0, 5))):
            n = draw(st.integers(0, 30))
            keys = np.array(draw(st.lists(st.integers(0, 12), min_size=n, max_size=n)), np.uint64) << np.uint64(40)
            counts = np.array(draw(st.lists(st.integers(0, 4), min_size=n, max_size=n)), np.int32)
            rows = ctx.reserve_instances(int(counts.sum()))
            rows[:] = np.arange(rows.size, dtype=np.float32).reshape(rows.shape) + 1000 * index
            first = ctx.num_instances - len(rows) + np.concatenate([[0], np.cumsum(counts)[:-1]])
            meshes = draw(st.lists(st.integers(0, 2), min_size=n, max_size=n))
            ctx.draws(keys, np.array(meshes), 1, first.astype(np.int32), counts)
            if draw(st.booleans()):
                ctx.state(draw(st.integers(0, 12)) << 40, np.zeros((), STATE_RECORD))
        out.append(ctx)
    return out


@SETTINGS
@given(contexts())
def test_merge_equals_a_stable_sort_of_the_concatenation(jobs: JobSystem, ctxs: list[RenderContext]) -> None:
    everything = np.concatenate([c.commands for c in ctxs])
    expected = everything[np.argsort(everything["key"], kind="stable")]
    for system in (None, jobs):
        merged = merge_sort(ctxs, system)
        for name in COMMAND.names:  # field by field: the aligned record's padding bytes are not data
            assert np.array_equal(merged[name], expected[name]), name


@SETTINGS
@given(contexts(), st.integers(2, 9))
def test_the_parallel_display_list_equals_the_serial_one(
    jobs: JobSystem, ctxs: list[RenderContext], chunks: int
) -> None:
    stream = merge_sort(ctxs)
    serial = build_display_list(stream, ctxs)
    parallel = build_display_list(stream, ctxs, jobs, chunks)
    assert parallel.ops.tobytes() == serial.ops.tobytes()
    assert np.array_equal(parallel.instances, serial.instances)
    # What the serial list says: every instance row of every draw, in stream order.
    draws = stream[stream["kind"] == DRAW]
    rows = [ctxs[d["context"]].instances[d["first"] : d["first"] + d["count"]] for d in draws]
    assert np.array_equal(
        serial.instances, np.concatenate(rows) if rows else np.zeros((0, INSTANCE_FLOATS), np.float32)
    )
    ops = serial.ops
    assert ops["count"][ops["kind"] == DRAW].sum() == len(serial.instances)
    assert np.count_nonzero(ops["kind"] == STATE) == np.count_nonzero(stream["kind"] == STATE)
    same = (ops["kind"][1:] == DRAW) & (ops["kind"][:-1] == DRAW) & (ops["mesh"][1:] == ops["mesh"][:-1])
    assert not same.any()  # neighbouring draws of one mesh and material became one instanced draw


def test_appending_many_draws_is_one_call() -> None:
    ctx = RenderContext()
    rows = ctx.reserve_instances(100_000)
    rows[:] = 1.0
    ctx.draws(np.arange(100_000, dtype=np.uint64), 0, 1, np.arange(100_000), np.ones(100_000, np.int32))
    assert ctx.num_commands == 100_000 and ctx.commands["first"][-1] == 99_999
    with pytest.raises(ValueError, match="instance range"):
        ctx.draws(np.zeros(1, np.uint64), 0, 1, np.array([99_999]), np.array([2]))


@pytest.fixture(scope="module")
def crowd() -> World:
    with World(compiled_clips(), 2) as world:
        populate(world, 200)
        world.frame(0.0)
        yield world


def test_a_crowd_frame_through_the_null_back_end(crowd: World) -> None:
    recorder = Recorder()
    recorder.enable()
    overview = framing(np.array([0.0, 0.8, 0.0]), 25.0, 320 / 180)  # the crowd is 21 m wide
    with Renderer(crowd, "null", size=(320, 180), camera=overview, recorder=recorder) as renderer:
        crowd.frame(1 / 60)
        assert renderer.render_frame() is None
        display = renderer.backend.submitted[-1]
    assert display is renderer.last
    # Every unit seen by the camera: each drew its clip's boxes (state, ground, then the characters).
    shapes = sum(len(renderer.scene.models[m].shapes) for m in renderer.scene.unit_model)
    assert len(display.instances) == shapes + 1
    assert display.ops["kind"][0] == STATE and display.draws >= 2
    assert display.bones is crowd.scene_graph.world
    scopes = {e[0] for t in recorder.frame_end().threads for e in t.scopes}
    assert set(PASSES) | {"gather", "build_display_list"} <= scopes


def test_units_outside_the_frustum_are_culled(crowd: World) -> None:
    roots = crowd.scene_graph.world[crowd.player.bone_offsets[:-1], :, 3]
    # Looking along +X from the crowd's west edge: only units east of the eye (and in the cone) are drawn.
    eye = (float(roots[:, 0].min()) + 5.0, 1.0, 0.0)
    camera = Camera(eye=eye, target=(eye[0] + 10.0, 1.0, 0.0), fov_y=30.0, aspect=1.0, near=0.1, far=100.0)
    with Renderer(crowd, "null", size=(100, 100), camera=camera) as renderer:
        renderer.render_frame()
        display = renderer.last
    drawn = set(np.asarray(display.instances[1:, BONE], np.int64).tolist())
    drawn_units = set(np.searchsorted(crowd.player.bone_offsets, sorted(drawn), side="right") - 1)
    planes = camera.frustum_planes()
    centres = crowd.scene_graph.world[renderer.unit_centre, :, 3]  # each unit's pelvis
    margin = renderer.table.radius[renderer.scene.unit_model]
    inside = np.all(centres @ planes[:, :3].T + planes[:, 3] >= -margin[:, None], axis=1)
    assert drawn_units == set(np.flatnonzero(inside).tolist())
    assert 0 < len(drawn_units) < len(roots) / 2
