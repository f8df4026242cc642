"""The 64-bit sort key: pack/unpack round-trip, depth order (opaque front to back, translucent back to front),
layer precedence, and a game's own layout."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from loligo.render.sort_key import DEFAULT_LAYOUT, SortKeyLayout, encode_depth

LAYOUT = DEFAULT_LAYOUT
NEAR, FAR = 0.1, 200.0


def field_values(layout: SortKeyLayout) -> st.SearchStrategy[dict[str, int]]:
    return st.fixed_dictionaries({name: st.integers(0, (1 << bits) - 1) for name, bits in layout.fields})


@st.composite
def layouts(draw: st.DrawFn) -> SortKeyLayout:
    """Random layouts: 1 to 6 fields of 1 to 32 bits, at most 64 in all."""
    widths = draw(st.lists(st.integers(1, 32), min_size=1, max_size=6))
    fields, total = [], 0
    for i, bits in enumerate(widths):
        if total + bits <= 64:
            fields.append((f"f{i}", bits))
            total += bits
    return SortKeyLayout(tuple(fields), layers=())


@settings(max_examples=200, deadline=None)
@given(st.data())
def test_pack_then_unpack_gives_the_fields_back(data: st.DataObject) -> None:
    layout = data.draw(st.one_of(st.just(LAYOUT), layouts()))
    values = data.draw(st.lists(field_values(layout), min_size=1, max_size=20))
    keys = layout.pack(**{name: [v[name] for v in values] for name, _ in layout.fields})
    assert keys.dtype == np.uint64
    unpacked = layout.unpack(keys)
    for name, _ in layout.fields:
        assert unpacked[name].tolist() == [v[name] for v in values]


@settings(max_examples=200, deadline=None)
@given(
    st.floats(NEAR, FAR), st.floats(NEAR, FAR), st.booleans(), field_values(LAYOUT).map(lambda v: v["material"]),
    field_values(LAYOUT).map(lambda v: v["material"]),
)  # fmt: skip
def test_opaque_draws_front_to_back_translucent_back_to_front(
    near: float, far: float, translucent: bool, material_a: int, material_b: int
) -> None:
    near, far = min(near, far), max(near, far)
    depths = encode_depth(np.array([near, far]), NEAR, FAR, translucent)
    layer = LAYOUT.layer("translucent" if translucent else "opaque")
    a, b = LAYOUT.pack(layer=layer, translucent=int(translucent), depth=depths, material=[material_a, material_b])
    if depths[0] == depths[1]:  # within one 24-bit step: the material decides
        assert (a < b) == (material_a < material_b) or material_a == material_b
    elif translucent:
        assert b < a  # the far one is drawn first
    else:
        assert a < b
    step = (FAR - NEAR) / ((1 << 24) - 1)
    if far - near > 2 * step:
        assert depths[0] != depths[1]  # 24 bits tell apart what is more than two steps apart


@settings(max_examples=200, deadline=None)
@given(field_values(LAYOUT), field_values(LAYOUT))
def test_viewport_then_layer_take_precedence_over_everything_below(a: dict[str, int], b: dict[str, int]) -> None:
    ka, kb = (int(LAYOUT.pack(**v)) for v in (a, b))
    if a["viewport"] != b["viewport"]:
        assert (ka < kb) == (a["viewport"] < b["viewport"])
    elif a["layer"] != b["layer"]:
        assert (ka < kb) == (a["layer"] < b["layer"])
    elif a["translucent"] != b["translucent"]:
        assert (ka < kb) == (a["translucent"] < b["translucent"])


def test_a_game_defines_its_own_layers_and_fields() -> None:
    layout = SortKeyLayout((("layer", 4), ("depth", 24), ("material", 8)), layers=("sky", "world", "hud"))
    sky, hud = layout.pack(layer=layout.layer("sky"), depth=99), layout.pack(layer=layout.layer("hud"), depth=0)
    assert sky < hud
    assert layout.unpack(hud)["layer"] == 2


@pytest.mark.parametrize(
    ("fields", "layers", "message"),
    [
        ((("a", 40), ("b", 30)), (), "64 in total"),
        ((("a", 8), ("a", 8)), (), "distinct"),
        ((("layer", 1),), ("x", "y", "z"), "do not fit"),
    ],
)
def test_a_layout_that_cannot_work_is_refused(fields: tuple, layers: tuple, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        SortKeyLayout(fields, layers)


def test_a_value_too_wide_for_its_field_or_an_unknown_field_is_refused() -> None:
    with pytest.raises(ValueError, match="'translucent' holds 1 bits"):
        LAYOUT.pack(translucent=2)
    with pytest.raises(ValueError, match="no sort key field"):
        LAYOUT.pack(colour=1)
