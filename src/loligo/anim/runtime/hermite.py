"""The 4-point Hermite curve of the BitSquid post: implicit tangents from the neighbouring points.

Between points ``i`` and ``i+1`` the value at ``u = (x - t_i) / (t_{i+1} - t_i)`` is the cubic Hermite segment
with tangents ``m_i = (D_{i+1} - D_{i-1}) / (t_{i+1} - t_{i-1})``, one-sided at the first and last point.
So a segment reads only ``D_{i-1} .. D_{i+2}``. Times are in samples. Rotation curves first bring the
neighbours into the hemisphere of ``D_i`` (their length is restored by the caller, after evaluation).
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(nogil=True, cache=True)
def segment_of(times: np.ndarray, lo: int, hi: int, x: float) -> int:
    """Index ``i`` in ``lo .. hi-2`` of the segment holding ``x``: the last point with ``t_i <= x``."""
    a = lo
    b = hi - 1
    while b - a > 1:
        mid = (a + b) // 2
        if times[mid] <= x:
            a = mid
        else:
            b = mid
    return a


@njit(nogil=True, cache=True)
def hermite4(
    times: np.ndarray, values: np.ndarray, im: int, i0: int, i1: int, ip: int, x: float, rotation: bool,
    out: np.ndarray,
) -> None:  # fmt: skip
    """Write into ``out (C,)`` the segment from point ``i0`` to ``i1`` at ``x``, with neighbours ``im`` and ``ip``
    (``-1`` where there is none: the tangent is one-sided there); rows of ``times (n,)`` and ``values (n, C)``."""
    c = values.shape[1]
    s1 = 1.0
    sm = 1.0
    sp = 1.0
    if rotation:
        d = 0.0
        for k in range(c):
            d += values[i0, k] * values[i1, k]
        s1 = -1.0 if d < 0.0 else 1.0
        if im >= 0:
            d = 0.0
            for k in range(c):
                d += values[i0, k] * values[im, k]
            sm = -1.0 if d < 0.0 else 1.0
        if ip >= 0:
            d = 0.0
            for k in range(c):
                d += s1 * values[i1, k] * values[ip, k]
            sp = -s1 if d < 0.0 else s1
    t0 = times[i0]
    t1 = times[i1]
    dt = t1 - t0
    u = (x - t0) / dt
    u2 = u * u
    u3 = u2 * u
    h00 = 2.0 * u3 - 3.0 * u2 + 1.0
    h10 = u3 - 2.0 * u2 + u
    h01 = -2.0 * u3 + 3.0 * u2
    h11 = u3 - u2
    for k in range(c):
        d0 = values[i0, k]
        d1 = s1 * values[i1, k]
        m0 = (d1 - sm * values[im, k]) / (t1 - times[im]) if im >= 0 else (d1 - d0) / dt
        m1 = (sp * values[ip, k] - d0) / (times[ip] - t0) if ip >= 0 else (d1 - d0) / dt
        out[k] = h00 * d0 + h10 * dt * m0 + h01 * d1 + h11 * dt * m1


@njit(nogil=True, cache=True)
def eval_segment(times: np.ndarray, values: np.ndarray, i: int, x: float, rotation: bool, out: np.ndarray) -> None:
    """Write into ``out (C,)`` the curve of points ``times (n,)``, ``values (n, C)`` at ``x`` in segment ``i``."""
    n = times.shape[0]
    if n == 1:
        for k in range(values.shape[1]):
            out[k] = values[0, k]
        return
    hermite4(times, values, i - 1 if i > 0 else -1, i, i + 1, i + 2 if i + 2 < n else -1, x, rotation, out)


@njit(nogil=True, cache=True)
def eval_curve(times: np.ndarray, values: np.ndarray, xs: np.ndarray, rotation: bool, out: np.ndarray) -> None:
    """Write into ``out (m, C)`` the curve at every ``xs (m,)`` (samples, clamped to the curve's ends)."""
    n = times.shape[0]
    for j in range(xs.shape[0]):
        x = min(max(xs[j], times[0]), times[n - 1])
        i = segment_of(times, 0, n, x) if n > 1 else 0
        eval_segment(times, values, i, x, rotation, out[j])


@njit(nogil=True, cache=True, error_model="numpy")
def segment_weights(
    tm: float, t0: float, t1: float, tp: float, x: float, has_m: bool, has_p: bool
) -> tuple[float, float, float, float]:
    """The segment of :func:`hermite4` at ``x`` as weights ``(wm, w0, w1, wp)`` of the points ``D_{i-1}, D_i,
    D_{i+1}, D_{i+2}`` at times ``tm, t0, t1, tp`` (``has_m``/``has_p`` false: no such neighbour, one-sided
    tangent, weight 0). Scalars only, so that a playback kernel can inline it (hemisphere signs are the caller's).
    """
    dt = t1 - t0
    u = (x - t0) / dt
    u2 = u * u
    u3 = u2 * u
    w0 = 2.0 * u3 - 3.0 * u2 + 1.0
    w1 = -2.0 * u3 + 3.0 * u2
    a = (u3 - 2.0 * u2 + u) * dt  # times the tangent at D_i
    b = (u3 - u2) * dt  # times the tangent at D_{i+1}
    wm = 0.0
    wp = 0.0
    if has_m:
        wm = -a / (t1 - tm)
        w1 -= wm
    else:
        w1 += a / dt
        w0 -= a / dt
    if has_p:
        wp = b / (tp - t0)
        w0 -= wp
    else:
        w1 += b / dt
        w0 -= b / dt
    return wm, w0, w1, wp


@njit(nogil=True, cache=True, error_model="numpy")
def unit_segment_weights(u: float, has_m: bool, has_p: bool) -> tuple[float, float, float, float]:
    """:func:`segment_weights` for points one sample apart (``t_{i-1}, t_i, t_{i+1}, t_{i+2} = t - 1, t, t + 1,
    t + 2``, a GRID track) at ``u = x - t_i``: no division left, and the same floats (its divisions are by 1 and
    2, exact)."""
    u2 = u * u
    u3 = u2 * u
    w0 = 2.0 * u3 - 3.0 * u2 + 1.0
    w1 = -2.0 * u3 + 3.0 * u2
    a = u3 - 2.0 * u2 + u
    b = u3 - u2
    wm = 0.0
    wp = 0.0
    if has_m:
        wm = -a * 0.5
        w1 -= wm
    else:
        w1 += a
        w0 -= a
    if has_p:
        wp = b * 0.5
        w0 -= wp
    else:
        w1 += b
        w0 -= b
    return wm, w0, w1, wp
