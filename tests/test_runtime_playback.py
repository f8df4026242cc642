"""Playback cursors: sequential playback, looping, seeks and ``CompressedClip.sample`` agree with each other and
with the Hermite curves of ``decompress()`` on every shared clip; random move sequences keep them agreeing; a
move allocates nothing."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import DATA
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from runtime_clips import CASES, allocations, assert_pose, case_id, compressed

from loligo.anim.clip import Clip
from loligo.anim.offline.compress import compress
from loligo.anim.runtime.compressed_clip import CompressedClip
from loligo.anim.runtime.layout import BITSQUID, GRID, SPARSE
from loligo.anim.runtime.playback import Playback, pose_buffers
from loligo.bench.compression_bench import shared_clip

RATES = (24.0, 30.0, 60.0, 144.0)


@pytest.fixture(scope="session")
def clip_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("lanim")


@pytest.fixture(scope="session")
def clip_of(clip_dir):
    cache: dict = {}

    def get(case) -> CompressedClip:
        if case not in cache:
            cache[case] = compressed(clip_dir, case)
        return cache[case]

    return get


def float64_player(clip: CompressedClip, **kw) -> Playback:
    return Playback(clip, out=pose_buffers(len(clip.bone_names), np.float64), **kw)


def test_the_cases_cover_every_track_encoding(clip_of):
    encodings = set()
    for case in CASES:
        encodings |= set(clip_of(case).layout.encoding.tolist())
    assert encodings == {GRID, SPARSE, BITSQUID}


@pytest.mark.parametrize("case", CASES, ids=case_id)
def test_sequential_playback_follows_the_curves_at_several_frame_rates(clip_of, case):
    clip = clip_of(case)
    for rate in RATES:
        curves = clip.decompress(rate=rate)  # the Hermite curves at m / rate
        player = float64_player(clip, loop=False)
        for m in range(curves.num_samples):
            if m:
                player.advance(1.0 / rate)
            assert math.isclose(player.time, m / rate, abs_tol=1e-9)
            expected = (curves.rotations[m], curves.translations[m], curves.scales[m])
            assert_pose(player.pose(), expected, f"{case_id(case)} at {rate} Hz, frame {m}")
        # Played on to the end (clamped), the cursor has read the whole stream linearly, no bit more.
        player.advance(clip.duration)
        assert player.time == clip.duration
        assert player.cursor[1] == clip.stream_bits


@pytest.mark.parametrize("case", CASES, ids=case_id)
def test_looping_playback_wraps_through_the_end_and_agrees_with_sample(clip_of, case):
    clip = clip_of(case)
    if clip.duration == 0:
        pytest.skip("a one-sample clip has nothing to loop")
    rng = np.random.default_rng(3)
    dt = clip.duration / 7.3  # never lands on the end exactly
    player = float64_player(clip, time=clip.duration * 0.9, loop=True)
    wraps = 0
    for _ in range(30):
        before = player.time
        player.advance(dt)
        assert 0.0 <= player.time < clip.duration
        assert math.isclose(player.time, (before + dt) % clip.duration, abs_tol=1e-9)
        if player.time < before:
            wraps += 1
            # Back at the start: the cursor restarted from jump frame 0 and read only a few blocks.
            assert player.cursor[0] <= math.floor(player.time * clip.sample_rate) + 1
        assert_pose(player.pose(), clip.sample(player.time), f"{case_id(case)} at {player.time:.4f} s")
    assert wraps >= 3
    # Playing backwards (negative speed) is a run of seeks; it wraps too.
    player.speed = -1.0
    for _ in range(10):
        player.advance(float(rng.uniform(0.01, clip.duration / 3)))
        assert_pose(player.pose(), clip.sample(player.time), f"{case_id(case)} backwards at {player.time:.4f} s")


@pytest.mark.parametrize("case", CASES, ids=case_id)
def test_random_seeks_agree_with_sample_and_with_playing_there(clip_of, case):
    clip = clip_of(case)
    rng = np.random.default_rng(7)
    player = float64_player(clip, loop=False)
    for t in np.concatenate((rng.uniform(-0.5, clip.duration + 0.5, 25), [0.0, clip.duration])):
        player.seek(float(t))
        assert player.time == min(max(float(t), 0.0), clip.duration)
        assert_pose(player.pose(), clip.sample(player.time), f"{case_id(case)} seek to {t:.4f} s")
        fresh = float64_player(clip, time=player.time, loop=False)  # placed there from its jump frame
        assert_pose(player.pose(), fresh.pose(), f"{case_id(case)} fresh player at {t:.4f} s")


MOVES = st.lists(
    st.one_of(
        st.tuples(st.just("advance"), st.floats(-0.3, 1.5)),
        st.tuples(st.just("seek"), st.floats(-2.0, 30.0)),
        st.tuples(st.just("loop"), st.booleans()),
        st.tuples(st.just("speed"), st.floats(-2.0, 3.0)),
    ),
    min_size=1,
    max_size=25,
)
PROPERTY_CASES = [("104_30", "default", 1e-4), ("12_01", "default", 1e-2), ("12_01", "bitsquid", 1e-2)]


@pytest.mark.parametrize("case", PROPERTY_CASES, ids=case_id)
@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(moves=MOVES)
def test_any_sequence_of_moves_lands_where_sample_says(clip_of, case, moves):
    clip = clip_of(case)
    player = float64_player(clip, loop=True)
    t, speed, loop = 0.0, 1.0, True
    for op, arg in moves:
        if op == "loop":
            player.loop = loop = arg
            continue
        if op == "speed":
            player.speed = speed = arg
            continue
        target = t + arg * speed if op == "advance" else arg
        if op == "advance":
            player.advance(arg)
        else:
            player.seek(arg)
        t = target % clip.duration if loop else min(max(target, 0.0), clip.duration)
        assert math.isclose(player.time, t, abs_tol=1e-9)
        assert_pose(player.pose(), clip.sample(player.time), f"{op} {arg} at {player.time:.4f} s")


def test_moves_allocate_nothing_over_1000_frames(clip_of):
    clip = clip_of(("104_30", "default", 1e-4))
    player = Playback(clip, time=3.0, loop=True)
    for _ in range(50):  # compile and warm up
        player.advance(1 / 60)
        player.seek(1.0)

    def frames() -> int:
        for frame in range(1000):
            player.advance(1 / 60)
            if frame % 100 == 0:
                player.seek(frame / 97)
        return 1010

    def empty() -> None:
        player._job.advance(0.0, 0, 0)  # the same kernel dispatch, no instance moved

    kept, peak, nrt = allocations(frames, empty)
    # One pose is 44 x 10 float32 (1760 bytes): a frame that allocated one would show in the peak.
    assert kept < 256
    assert peak < 256
    assert nrt == 0


def test_state_per_instance_does_not_grow_with_the_clip(clip_of):
    long = Playback(clip_of(("104_30", "default", 1e-4)))  # 273 samples
    short = Playback(clip_of(("76_07", "default", 1e-4)))  # 4 samples
    assert long.clip.layout.num_tracks == short.clip.layout.num_tracks
    assert long.state_bytes == short.state_bytes
    assert long.state_bytes < 512 * long.clip.layout.num_tracks + 256  # a window of 4 keys per track


def test_caller_buffers_are_checked(clip_of):
    clip = clip_of(("127_14", "default", 1e-4))
    b = len(clip.bone_names)
    rot, tr, sc = pose_buffers(b)
    with pytest.raises(ValueError, match="rotations"):
        Playback(clip, out=(np.zeros((b, 3), np.float32), tr, sc))
    with pytest.raises(ValueError, match="scales"):
        Playback(clip, out=(rot, tr, np.zeros((b, 3), np.int32)))
    with pytest.raises(ValueError, match="contiguous"):
        Playback(clip, out=(rot, np.zeros((b, 6), np.float32)[:, :3], sc))
    player = Playback(clip, out=(rot, tr, sc))
    assert player.advance(0.1)[0] is rot


@pytest.mark.parametrize("samples", [1, 5])
def test_clips_without_animated_tracks_play_their_constant_pose(samples):
    source = shared_clip(DATA, "acl", "127_14")
    still = Clip(source.skeleton, source.sample_rate, *(np.repeat(a[:1], samples, axis=0) for a in
                 (source.rotations, source.translations, source.scales)))  # fmt: skip
    clip = compress(still)
    assert clip.layout.num_tracks == 0
    player = float64_player(clip, loop=True)
    for dt in (0.1, 0.5, -0.2):
        player.advance(dt)
        assert 0.0 <= player.time <= clip.duration
        assert_pose(player.pose(), clip.sample(player.time), f"{samples} samples at {player.time}")
