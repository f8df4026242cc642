"""Time ``loligo.anim.error.measure_error`` on a 3000-sample, 60-bone clip.

The baseline in the same run is forward kinematics of both clips (``Clip.to_object_space``), the least any
object-space metric must do; the ratio says what the metric costs on top, independent of machine load.
Run: ``.venv/bin/python benchmarks/error_metric.py``.
"""

from __future__ import annotations

import time

import numpy as np

from loligo.anim import Clip, Skeleton
from loligo.anim.error import measure_error
from loligo.math.quat import quat_normalize


def best_of(fn, runs: int = 5) -> float:
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def main(samples: int = 3000, bones: int = 60) -> None:
    rng = np.random.default_rng(0)
    parents = [-1] + [int(rng.integers(0, i)) for i in range(1, bones)]
    skeleton = Skeleton([f"bone{i}" for i in range(bones)], parents)
    ref = Clip(
        skeleton, 30.0, quat_normalize(rng.normal(size=(samples, bones, 4))), rng.normal(size=(samples, bones, 3))
    )
    cand = Clip(
        skeleton,
        30.0,
        quat_normalize(ref.rotations + 1e-4 * rng.normal(size=ref.rotations.shape)),
        ref.translations + 1e-4,
    )
    baseline = best_of(lambda: (ref.to_object_space(), cand.to_object_space()))
    print(f"{samples} samples x {bones} bones; baseline (FK of both clips) {baseline * 1e3:.1f} ms")
    print(f"{'case':<28}{'ms':>10}{'x baseline':>12}")
    for label, kwargs in (
        ("matrix", {}),
        ("matrix + local errors", {"local": True}),
        ("qvv (ACL's composition)", {"composition": "qvv"}),
    ):
        t = best_of(lambda kwargs=kwargs: measure_error(ref, cand, **kwargs))
        print(f"{label:<28}{t * 1e3:>10.1f}{t / baseline:>12.2f}")


if __name__ == "__main__":
    main()
