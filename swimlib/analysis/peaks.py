"""Local maxima of a sampled signal, selected by separation and prominence.

The same peaks as ``scipy.signal.find_peaks(x, distance=..., prominence=...)`` (the two selections swimlib uses; the
tests compare both on random and plateau-laden signals), without importing scipy.signal: with SciPy 1.17 that import
alone takes about 1 s, longer than stages 1 and 2 of the default run together.
"""
from __future__ import annotations

import numpy as np


def find_peaks(x, distance: float | None = None, prominence: float | None = None) -> np.ndarray:
    """Indices of the local maxima of ``x`` (1-D), in increasing order.

    A maximum is a sample, or the middle sample (rounded down) of a run of equal samples, whose neighbours on both
    sides are lower; the first and last samples never are. Then, as SciPy does:

    1. ``distance`` (samples): the peaks are visited from the highest down, and each one kept removes every other
       peak closer than ``distance`` to it;
    2. ``prominence`` (signal units): a peak is kept when it rises at least this far above the higher of its two
       bases, the lowest sample on each side before the signal exceeds the peak (or the signal ends).
    """
    x = np.asarray(x, dtype=float)
    if x.ndim != 1:
        raise ValueError(f"find_peaks: the signal must be 1-D, got shape {x.shape}")
    peaks = _local_maxima(x)
    if distance is not None and peaks.size > 1:
        peaks = peaks[_keep_by_distance(peaks, x[peaks], int(np.ceil(distance)))]
    if prominence is not None and peaks.size:
        peaks = peaks[prominences(x, peaks) >= prominence]
    return peaks


def _local_maxima(x: np.ndarray) -> np.ndarray:
    if x.size < 3:
        return np.zeros(0, dtype=np.intp)
    change = np.flatnonzero(np.diff(x) != 0) + 1          # starts of the runs of equal samples
    start = np.concatenate(([0], change))
    stop = np.concatenate((change, [x.size])) - 1           # last sample of each run
    value = x[start]
    inner = np.arange(1, start.size - 1)
    is_max = (value[inner - 1] < value[inner]) & (value[inner + 1] < value[inner])
    runs = inner[is_max]
    return ((start[runs] + stop[runs]) // 2).astype(np.intp)


def _keep_by_distance(peaks: np.ndarray, height: np.ndarray, distance: int) -> np.ndarray:
    keep = np.ones(peaks.size, dtype=bool)
    for j in np.argsort(height)[::-1]:                      # the same order as SciPy: highest first
        if keep[j]:
            near = np.abs(peaks - peaks[j]) < distance
            near[j] = False
            keep &= ~near
    return keep


def prominences(x, peaks) -> np.ndarray:
    """Prominence of each peak of ``x``: its height above the higher of its two bases (see `find_peaks`)."""
    x = np.asarray(x, dtype=float)
    out = np.empty(len(peaks))
    for k, p in enumerate(peaks):
        higher_left = np.flatnonzero(x[:p] > x[p])
        higher_right = np.flatnonzero(x[p + 1:] > x[p])
        lo = higher_left[-1] + 1 if higher_left.size else 0
        hi = p + 1 + higher_right[0] if higher_right.size else x.size
        out[k] = x[p] - max(x[lo:p + 1].min(), x[p:hi].min())
    return out
