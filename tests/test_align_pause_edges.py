"""A pause given back what the aligner stretched a word's edge phone over (align/pause_edges.py)."""

from __future__ import annotations

import numpy as np

from animatronic.align.pause_edges import give_back
import articulatory
from articulatory import needs

RATE = 16000


def _signal() -> np.ndarray:
    """0-1 s: room noise (-60 dB) with a click at 0.40 s; 1.0-1.5 s: speech (-20 dB);
    1.5-2.5 s: room noise again."""
    rng = np.random.default_rng(0)
    x = 0.001 * rng.normal(size=int(2.5 * RATE))
    x[int(0.40 * RATE):int(0.405 * RATE)] += 0.3
    x[int(1.0 * RATE):int(1.5 * RATE)] += 0.1 * rng.normal(size=int(0.5 * RATE))
    return x


def test_a_first_phone_stretched_over_the_pause_starts_where_the_sound_does() -> None:
    # "dh" starts at the click (0.40 s) and holds 0.6 s of the pause; the front end expects 60 ms
    phones = [("pau", 0.0, 0.40), ("dh", 0.40, 1.06), ("ih", 1.06, 1.5), ("pau", 1.5, 2.5)]
    spans = [(0.40, 1.5, 1.1, 0.06, 0.14)]   # the word as long as expected: pace 1
    got, moved = give_back(phones, spans, _signal(), RATE, "pau")
    assert abs(got[1][1] - 1.0) <= 0.01 and got[0] == ("pau", 0.0, got[1][1])
    assert got[2:] == phones[2:]
    assert moved == {0.40: got[1][1]}           # the word's start goes with it


def test_a_last_phone_stretched_into_the_pause_ends_where_the_sound_does() -> None:
    phones = [("pau", 0.0, 1.0), ("ih", 1.0, 1.44), ("s", 1.44, 2.2), ("pau", 2.2, 2.5)]
    spans = [(1.0, 2.2, 1.2, 0.14, 0.06)]
    got, moved = give_back(phones, spans, _signal(), RATE, "pau")
    assert moved == {2.2: got[2][2]}
    assert abs(got[2][2] - 1.5) <= 0.01 and got[3] == ("pau", got[2][2], 2.5)


def test_phones_of_their_expected_length_and_stops_are_left_alone() -> None:
    x = _signal()
    # "dh" 3x its expected 60 ms but not 100 ms more: a slow speaker, not the pause
    slow = [("pau", 0.0, 0.82), ("dh", 0.82, 1.0), ("ih", 1.0, 1.5), ("pau", 1.5, 2.5)]
    assert give_back(slow, [(0.82, 1.5, 0.68, 0.06, 0.14)], x, RATE, "pau") == (slow, {})
    # a stop's closure is silence of its own
    stop = [("pau", 0.0, 0.40), ("b", 0.40, 1.06), ("ih", 1.06, 1.5), ("pau", 1.5, 2.5)]
    assert give_back(stop, [(0.40, 1.5, 1.1, 0.06, 0.14)], x, RATE, "pau") == (stop, {})
    # a phone inside a word, not beside a pause
    inner = [("pau", 0.0, 0.40), ("ih", 0.40, 0.45), ("s", 0.45, 1.5), ("pau", 1.5, 2.5)]
    assert give_back(inner, [(0.40, 1.5, 1.1, 0.06, 0.14)], x, RATE, "pau")[0][1:3] == inner[1:3]


@needs("mocha/fsew0_001.wav", "mocha/fsew0_001.lab")
def test_the_sentence_after_a_pause_starts_where_its_sound_does(tmp_path) -> None:
    """The MOCHA sentence three times over: at each join the recording's own opening click lies
    in the pause, and "This" was started there, its /dh/ holding 300 ms of the pause. Now each
    /dh/ starts within 40 ms of the labelled one, and its word with it."""
    import soundfile

    from animatronic.align import align_audio
    root = articulatory.root()
    x, rate = soundfile.read(root / "mocha" / "fsew0_001.wav", dtype="float32")
    soundfile.write(tmp_path / "three.wav", np.tile(x, 3), rate)
    labelled = 0.35                       # the .lab's /dh/ start in each copy
    got = align_audio(tmp_path / "three.wav", " ".join(["This was easy for us."] * 3), "en")
    starts = [w[0] for w in got.words if w[2] == "This"]
    for k, start in enumerate(starts):
        dh = next(p for p in got.phones if p.label == "dh" and p.start >= start - 1e-9)
        assert dh.start == start
        assert abs(dh.start - (k * len(x) / rate + labelled)) <= 0.04, (k, dh)
