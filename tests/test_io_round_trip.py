"""Every shared clip through every exporter: what is read back is the same motion (object space, 1e-4 cm)."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import BVH_UNITS, DATA

from loligo.anim.error import measure_error
from loligo.errors import FormatError
from loligo.io import load_clips, save_clip

TOLERANCE = 1e-6  # metres: 1e-4 cm, the bound for export then import
EXPORTS = [".bvh", ".acl.sjson", ".npz"]


def _sources() -> list[tuple[str, object]]:
    out = [(f"bvh/{p.name}", BVH_UNITS[p.stem]) for p in sorted((DATA / "bvh").glob("*.bvh"))]
    out += [(f"gltf/{p.name}", None) for p in sorted((DATA / "gltf").glob("*.gl*"))]
    out += [
        (f"acl/{p.name}", None)
        for p in sorted((DATA / "acl").glob("*.acl.sjson"))
        if not p.name.startswith(("track_list", "format_reference"))
    ]
    return out


@pytest.mark.parametrize("ext", EXPORTS)
@pytest.mark.parametrize(("source", "unit"), _sources(), ids=lambda v: v if isinstance(v, str) else "")
def test_export_then_import_keeps_the_motion(source: str, unit: float | None, ext: str, tmp_path) -> None:
    clips = load_clips(DATA / source, unit=unit)
    assert clips, source
    for i, clip in enumerate(clips):
        target = tmp_path / f"clip{i}{ext}"
        has_scale = not np.allclose(clip.scales, 1.0, atol=1e-6)
        if ext == ".bvh" and has_scale:
            # BVH has no scale channels: refusing beats dropping the scale silently.
            with pytest.raises(FormatError, match="scale"):
                save_clip(clip, target)
            assert list(tmp_path.iterdir()) == []
            continue
        save_clip(clip, target)
        back = load_clips(target)[0]
        assert back.num_samples == clip.num_samples
        assert back.sample_rate == pytest.approx(clip.sample_rate, rel=1e-9)
        assert measure_error(clip, back).max < TOLERANCE
