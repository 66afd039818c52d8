"""Temporal-resistance extents h_bw, h_fw (docs/model.md, paper eq. 16) and look-ahead extents g.

One right-to-left and one left-to-right pass, O(N). Every time difference is floored at 1 ms.
"""

from __future__ import annotations

import numpy as np

#: Every time difference that builds an extent is floored at this (docs/model.md: two
#: target instants can coincide when anchors differ).
MIN_EXTENT = 0.001


def resistance_extents(t: np.ndarray, k: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(h_bw, h_fw) for target instants t and resistances k of one channel; inf where unbounded.

    h_fw[i] = d_i if k_{i+1} >= 1 else d_i + k_{i+1} * h_fw[i+1], with d_i = t_{i+1} - t_i floored,
    h_fw[N-1] = inf, k * inf = inf for k > 0 and 0 * inf = 0; h_bw mirrors it.
    """
    n = len(t)
    gaps = np.maximum(np.diff(t), MIN_EXTENT).tolist()
    kk = k.tolist()
    inf = float("inf")
    h_fw = [inf] * n
    for i in range(n - 2, -1, -1):
        kn = kk[i + 1]
        h_fw[i] = gaps[i] if (kn >= 1.0 or kn == 0.0) else gaps[i] + kn * h_fw[i + 1]
    h_bw = [inf] * n
    for i in range(1, n):
        kp = kk[i - 1]
        h_bw[i] = gaps[i - 1] if (kp >= 1.0 or kp == 0.0) else gaps[i - 1] + kp * h_bw[i - 1]
    return np.asarray(h_bw), np.asarray(h_fw)


def lookahead_extents(t: np.ndarray, start: np.ndarray, end: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(g_bw, g_fw) of the look-ahead shape: distance to the neighbouring target instant, or to the
    segment's own edge where there is no neighbour on that side; floored at 1 ms."""
    d = np.diff(t)
    g_fw = np.empty_like(t)
    g_bw = np.empty_like(t)
    g_fw[:-1] = d
    g_fw[-1] = end[-1] - t[-1]
    g_bw[1:] = d
    g_bw[0] = t[0] - start[0]
    return np.maximum(g_bw, MIN_EXTENT), np.maximum(g_fw, MIN_EXTENT)
