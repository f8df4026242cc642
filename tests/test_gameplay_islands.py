"""Islands against a breadth-first search of the event graph, global entities and commuting slots left out,
the packing onto jobs, and the island build's one-entity-one-island guarantee."""

from __future__ import annotations

from collections import deque

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from loligo.gameplay import IslandBuilder


def _bfs_components(index: np.ndarray, joins: np.ndarray) -> list[set[int]]:
    """Reference: events are connected when they share a joining entity; each component as a set of events."""
    by_entity: dict[int, list[int]] = {}
    for e, (row, mask) in enumerate(zip(index, joins, strict=True)):
        for x, j in zip(row, mask, strict=True):
            if j:
                by_entity.setdefault(int(x), []).append(e)
    seen = [False] * len(index)
    components = []
    for start in range(len(index)):
        if seen[start]:
            continue
        seen[start], todo, component = True, deque([start]), set()
        while todo:
            e = todo.popleft()
            component.add(e)
            for x, j in zip(index[e], joins[e], strict=True):
                for other in by_entity.get(int(x), []) if j else []:
                    if not seen[other]:
                        seen[other] = True
                        todo.append(other)
        components.append(component)
    return components


@st.composite
def event_graphs(draw):
    entities = draw(st.integers(1, 40))
    events = draw(st.integers(0, 80))
    slots = draw(st.integers(1, 3))
    index = np.array(draw(st.lists(st.lists(st.integers(0, entities - 1), min_size=slots, max_size=slots),
                                   min_size=events, max_size=events)), dtype=np.int32).reshape(events, slots)  # fmt: skip
    is_global = np.array(draw(st.lists(st.booleans(), min_size=entities, max_size=entities)))
    commuting = np.array(draw(st.lists(st.booleans(), min_size=slots, max_size=slots)))
    joins = ~is_global[index] & ~commuting
    return entities, index, joins, is_global


@settings(max_examples=300, deadline=None)
@given(event_graphs())
def test_islands_are_the_connected_components_of_the_event_graph(graph) -> None:
    entities, index, joins, is_global = graph
    builder = IslandBuilder(entities)
    for _ in range(2):  # a second frame on the same builder: its work arrays were reset
        islands = builder.build(index, joins)
        expected = _bfs_components(index, joins)
        got: dict[int, set[int]] = {}
        for e, rank in enumerate(islands.event_rank):
            got.setdefault(int(rank), set()).add(e)
        assert sorted(map(sorted, got.values())) == sorted(map(sorted, expected))
        assert islands.count == len(expected) == len(islands.sizes)
        # ranked largest first, ties by first event
        keys = [(-len(got[r]), min(got[r])) for r in range(islands.count)]
        assert keys == sorted(keys)
        assert [len(got[r]) for r in range(islands.count)] == islands.sizes.tolist()
        # each joining entity is in exactly one island, the one of its events; globals in none
        assert len(set(islands.entities.tolist())) == len(islands.entities)
        assert set(islands.entities.tolist()) == {
            int(x) for x, j in zip(index.ravel(), joins.ravel(), strict=True) if j
        }
        assert not is_global[islands.entities].any()
        for x, rank in zip(islands.entities, islands.entity_rank, strict=True):
            events_of_x = np.flatnonzero(((index == x) & joins).any(axis=1))
            assert set(islands.event_rank[events_of_x].tolist()) == {int(rank)}
        if len(index):
            assert islands.largest_share == islands.sizes[0] / len(index)


@settings(max_examples=200, deadline=None)
@given(event_graphs(), st.integers(1, 6))
def test_packing_puts_each_island_on_one_job_and_keeps_event_order(graph, bins: int) -> None:
    entities, index, joins, _ = graph
    islands = IslandBuilder(entities).build(index, joins)
    jobs = islands.pack(bins)
    assert len(jobs) == bins
    everything = np.concatenate(jobs)
    assert sorted(everything.tolist()) == list(range(len(index)))
    for events in jobs:
        assert (np.diff(events) > 0).all()  # emission order inside a job, so inside each island
    owner = {}
    for j, events in enumerate(jobs):
        for rank in set(islands.event_rank[events].tolist()):
            assert owner.setdefault(rank, j) == j
    # longest processing time first: no job is more than the largest island above the lightest one
    loads = sorted(len(e) for e in jobs)
    if len(index):
        assert loads[-1] - loads[0] <= islands.sizes[0]


def test_a_player_in_every_event_makes_one_island_unless_left_out() -> None:
    player, crowd = 0, np.arange(1, 101, dtype=np.int32)
    index = np.stack([np.zeros(100, np.int32), crowd], axis=1)
    joined = IslandBuilder(101).build(index, np.ones((100, 2), bool))
    assert joined.count == 1 and joined.largest_share == 1.0
    left_out = np.ones((100, 2), bool)
    left_out[:, player] = False  # global player, or a commuting slot
    split = IslandBuilder(101).build(index, left_out)
    assert split.count == 100 and split.largest_share == 0.01
