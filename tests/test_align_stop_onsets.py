"""stop_onsets.split_closures on signals made to measure: a /ð/ said as a stop (silence, a
release, silence again) gives its stop the second silence; a stop with one closure, a release
too late to be a short closure's, or after a phone that is not /ð θ/ is left where it was."""

from __future__ import annotations

import numpy as np

from animatronic.align.stop_onsets import split_closures

RATE = 16000


def _signal(pieces: list[tuple[str, float]]) -> np.ndarray:
    """Concatenated stretches: 'vowel' (harmonics of 200 Hz), 'silence' (noise 60 dB down),
    'burst' (white noise at the vowel's level)."""
    rng = np.random.default_rng(7)
    out = []
    for kind, seconds in pieces:
        n = int(round(seconds * RATE))
        t = np.arange(n) / RATE
        if kind == "vowel":
            out.append(sum(np.sin(2 * np.pi * 200 * k * t) / k for k in range(1, 20)) * 0.3)
        elif kind == "burst":
            out.append(rng.normal(0, 0.3, n))
        else:
            out.append(rng.normal(0, 0.0003, n))
    return np.concatenate(out)


def _phones(prev: str = "dh") -> list[tuple[str, float, float]]:
    # as the aligner placed them: the fricative on the vowel's end, the stop from the first silence
    return [("uw", 0.0, 0.08), (prev, 0.08, 0.10), ("p", 0.10, 0.20), ("l", 0.20, 0.30)]


def test_a_release_between_two_silences_ends_the_fricative_said_as_a_stop():
    x = _signal([("vowel", 0.10), ("silence", 0.012), ("burst", 0.012), ("silence", 0.076),
                 ("vowel", 0.10)])
    phones, moved = split_closures(_phones(), x, RATE)
    labels = [p[0] for p in phones]
    assert labels == ["uw", "dh", "p", "l"]
    (_, _, uw_end), (_, dh_start, dh_end), (_, p_start, p_end), _ = phones
    assert uw_end == dh_start == 0.10                 # the fricative is its closure and release
    assert abs(p_start - 0.124) <= 0.005              # the lips' closure: after the release
    assert p_end == 0.20
    assert moved == {0.10: p_start, 0.08: 0.10}
    assert all(a[2] == b[1] for a, b in zip(phones, phones[1:]))


def test_one_closure_is_left_alone():
    x = _signal([("vowel", 0.10), ("silence", 0.10), ("vowel", 0.10)])
    assert split_closures(_phones(), x, RATE) == (_phones(), {})


def test_a_release_too_late_for_a_short_closure_is_left_alone():
    # a click in the middle of a long closure (a diphone join's, a lip smack) is not a release
    x = _signal([("vowel", 0.10), ("silence", 0.045), ("burst", 0.010), ("silence", 0.045),
                 ("vowel", 0.10)])
    assert split_closures(_phones(), x, RATE) == (_phones(), {})


def test_only_after_dh_or_th():
    x = _signal([("vowel", 0.10), ("silence", 0.012), ("burst", 0.012), ("silence", 0.076),
                 ("vowel", 0.10)])
    assert split_closures(_phones("s"), x, RATE) == (_phones("s"), {})
    assert split_closures(_phones("th"), x, RATE)[1] != {}
