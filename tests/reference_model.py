"""A second, deliberately naive implementation of docs/model.md, for the tests only.

Plain Python floats and loops, every segment at every frame, written from docs/model.md's formulas
without sharing code with `animatronic.engine.model`: the engine must agree with it to 1e-6 mm.
Input: a list of (phoneme_key, start, end) after label mapping, and a parsed parameter dict of the
form {coef: {phoneme: {channel: value}}} produced by `coefficients_of` below.
"""

from __future__ import annotations

import math

INF = float("inf")


def fill_and_split(segs, silence=None, silence_max=None):
    out = []
    prev = 0.0
    for ph, a, b in segs:
        if silence is not None and a - prev > 1e-9:
            out.append((silence, prev, a))
        out.append((ph, a, b))
        prev = b
    if silence is not None and silence_max is not None:
        split = []
        for ph, a, b in out:
            if ph == silence:
                n = max(1, math.ceil((b - a) / silence_max - 1e-9))
                for k in range(n):
                    split.append((ph, a + (b - a) * k / n, b if k == n - 1 else a + (b - a) * (k + 1) / n))
            else:
                split.append((ph, a, b))
        out = split
    return out


def trajectory(segs, coef, channel, rate, model="cosi", shape="look-ahead", times=None, lead=0.0):
    """F(t_n) for one channel at t_n = n / rate (or at the given times); `lead` (s) shifts every
    segment that much earlier before the model, the frames staying where they are."""
    N = len(segs)
    get = lambda name, i: coef[name][segs[i][0]][channel]  # noqa: E731
    t = [segs[i][1] + get("anchor", i) * (segs[i][2] - segs[i][1]) for i in range(N)]
    fl = lambda x: max(x, 0.001)  # noqa: E731

    h_fw = [INF] * N
    for i in range(N - 2, -1, -1):
        k = get("resistance", i + 1)
        d = fl(t[i + 1] - t[i])
        if k >= 1:
            h_fw[i] = d
        else:
            nxt = h_fw[i + 1]
            h_fw[i] = d + (0.0 if k == 0 else (INF if nxt == INF else k * nxt))
    h_bw = [INF] * N
    for i in range(1, N):
        k = get("resistance", i - 1)
        d = fl(t[i] - t[i - 1])
        if k >= 1:
            h_bw[i] = d
        else:
            prv = h_bw[i - 1]
            h_bw[i] = d + (0.0 if k == 0 else (INF if prv == INF else k * prv))

    g_fw = [fl(t[i + 1] - t[i]) if i < N - 1 else fl(segs[i][2] - t[i]) for i in range(N)]
    g_bw = [fl(t[i] - t[i - 1]) if i > 0 else fl(t[i] - segs[i][1]) for i in range(N)]

    if times is None:
        n_frames = math.floor(segs[-1][2] * rate + 1e-9) + 1
        times = [n / rate for n in range(n_frames)]
    out = []
    for tn in times:
        logw = []
        shp = []
        for i in range(N):
            tau = tn - (t[i] - lead)
            alpha = get("alpha", i)
            if tau <= 0:
                logd = math.log(alpha) - get("theta_bw", i) * abs(tau) ** get("c_bw", i)
            else:
                logd = math.log(alpha) - get("theta_fw", i) * abs(tau) ** get("c_fw", i)
            logr = 0.0
            s = 1.0
            if model == "cosi":
                h = h_bw[i] if tau < 0 else h_fw[i]
                if h != INF:
                    logr = -6.0 * abs(tau / h) ** 4
                if tau < 0:
                    g = g_bw[i] if shape == "look-ahead" else 1.0
                    s = 1.0 + get("beta_bw", i) * abs(tau / g) ** get("p_bw", i)
                else:
                    g = g_fw[i] if shape == "look-ahead" else 1.0
                    s = 1.0 + get("beta_fw", i) * abs(tau / g) ** get("p_fw", i)
            logw.append(logd + logr)
            shp.append(s)
        m = max(logw)
        num = sum(get("target", i) * shp[i] * math.exp(logw[i] - m) for i in range(N))
        den = sum(math.exp(lw - m) for lw in logw)
        out.append(num / den)
    return out


def coefficients_of(paramset):
    """{coef: {phoneme: {channel: value}}} from a ParamSet (data only, no engine code)."""
    from animatronic.engine.params import COEFFICIENTS
    return {name: {ph: {ch: float(paramset.table[k, p, c]) for c, ch in enumerate(paramset.channels)}
                   for p, ph in enumerate(paramset.phonemes)}
            for k, name in enumerate(COEFFICIENTS)}
