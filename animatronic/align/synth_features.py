"""Spectral features for alignment by synthesis: log-mel spectra and cepstra, normalised per utterance.

Both recordings (the template and the audio to align) go through the same mel filterbank over the
band both have (0 Hz to the lower of the two Nyquist frequencies), so two sample rates need no
resampling. Per-utterance mean and variance normalisation of every coefficient removes what a
different voice, microphone or level adds to the whole recording (cepstral mean normalisation,
done on log-mel bands); deltas carry the direction of spectral change, which is what a boundary is.
Measured choices (docs/align.md): 26 bands, 25 ms windows every 5 ms; 40 bands or cepstra for the
warping path did no better; 13 cepstra with deltas and delta-deltas for the phone models.
"""

from __future__ import annotations

import numpy as np
from python_speech_features import sigproc
from python_speech_features.base import get_filterbanks
from scipy.fft import dct
from scipy.ndimage import correlate1d

HOP = 0.005          # s between frames: 20 ms accuracy needs a grid finer than 10 ms
WINDOW = 0.025       # s per analysis window
BANDS = 26
CEPSTRA = 13
DELTA_SPAN = 2       # frames either side in the delta regression
FLOOR = 1e-10        # power floor before the log (digital silence)
#: The level envelope (where a stop's release after a pause is, synth_refine): above the voice
#: bar and low-frequency rumble, a window short enough for a few ms, long enough to span a
#: voice period of 125 Hz, a value every millisecond.
ENVELOPE_LOW_HZ = 300.0
ENVELOPE_WINDOW = 0.008
ENVELOPE_STEP = 0.001
ENVELOPE_PAD = 0.05      # s of reflection either side in the filtering (the high-pass rings ~10 ms)


def frame_time(i: np.ndarray | int, hop: float = HOP) -> np.ndarray | float:
    """The centre (s) of frame `i` of a recording framed every `hop` seconds."""
    return np.asarray(i) * hop + WINDOW / 2


def effective_hop(hop: float, rate: int) -> float:
    """The frame spacing (s) `mel_power` really uses for `hop` at `rate`: a whole number of
    samples (at 44.1 kHz, 5 ms is 220.5 samples; taking it for 5 ms drifts 11 ms in 5 s)."""
    return max(1, round(hop * rate)) / rate


def mel_power(samples: np.ndarray, rate: int, top_hz: float, hop: float = HOP) -> np.ndarray:
    """Mel-band power spectra (frames x BANDS) of `samples`, up to `top_hz`, one frame every
    `effective_hop(hop, rate)` seconds."""
    nfft = 1 << int(np.ceil(np.log2(WINDOW * rate)))
    # the step in samples, as a time psf turns back into exactly that many samples
    step = (max(1, round(hop * rate)) + 0.25) / rate
    # python_speech_features' fbank, step by step, but for the framing: its framesig builds a
    # frames x samples index matrix (a third of the time on 10 s of speech); numpy's window view
    # holds the same frames with no copy (the same numbers: tests/test_align_synthesis.py)
    frames = _frames(sigproc.preemphasis(np.asarray(samples, dtype=np.float64), 0.97),
                     int(sigproc.round_half_up(WINDOW * rate)), int(sigproc.round_half_up(step * rate)))
    power = sigproc.powspec(frames, nfft) @ get_filterbanks(BANDS, nfft, rate, 0, top_hz).T
    return np.maximum(power, FLOOR)


def _frames(signal: np.ndarray, length: int, step: int) -> np.ndarray:
    """python_speech_features.sigproc.framesig's frames (the last zero-padded), as a view."""
    count = 1 if len(signal) <= length else 1 + int(np.ceil((len(signal) - length) / step))
    padded = np.concatenate([signal, np.zeros((count - 1) * step + length - len(signal))])
    return np.lib.stride_tricks.sliding_window_view(padded, length)[::step][:count]


def envelope(samples: np.ndarray, rate: int, window_s: float = ENVELOPE_WINDOW) -> np.ndarray:
    """The level (dB) of `samples` above ENVELOPE_LOW_HZ, one value every ENVELOPE_STEP seconds
    (value k: the Hann window of `window_s` seconds centred at k * ENVELOPE_STEP); zero-phase
    filtering, so no delay."""
    return level_of(highpass(samples, rate), rate, window_s)


def highpass(samples: np.ndarray, rate: int) -> np.ndarray:
    """`samples` above ENVELOPE_LOW_HZ, zero-phase.

    The high-pass is a second-order Butterworth applied forwards and backwards (what
    scipy.signal.sosfiltfilt does with butter(2, ENVELOPE_LOW_HZ, "highpass")), done in the
    frequency domain with that filter's squared magnitude: importing scipy.signal costs 0.5 s of
    CPU, a quarter of the Italian command's time (docs/performance.md); tests/test_align_synthesis.py
    checks it against scipy's (within 0.05 dB but at the ends)."""
    x = np.asarray(samples, dtype=np.float64)
    # extended at both ends by its odd reflection, as sosfiltfilt does, so the filter starts and
    # ends on the signal's own course, not on a step to zero
    pad = min(int(ENVELOPE_PAD * rate), len(x) - 1)
    extended = np.concatenate([2 * x[0] - x[pad:0:-1], x, 2 * x[-1] - x[-2:-pad - 2:-1]])
    nfft = 1 << int(np.ceil(np.log2(len(extended) + pad)))
    spectrum = np.fft.rfft(extended, nfft)
    # the bilinear-transform Butterworth's magnitude, squared (forwards and backwards)
    warp = np.tan(np.pi * np.fft.rfftfreq(nfft, 1.0 / rate)[1:] / rate)
    gain = np.zeros(len(spectrum))
    gain[1:] = 1.0 / (1.0 + (np.tan(np.pi * ENVELOPE_LOW_HZ / rate) / np.maximum(warp, 1e-300)) ** 4)
    return np.fft.irfft(spectrum * gain, nfft)[pad:pad + len(x)]


def level_of(high: np.ndarray, rate: int, window_s: float) -> np.ndarray:
    """The level (dB) of `high` in a Hann window of `window_s` seconds, every ENVELOPE_STEP."""
    window = np.hanning(max(3, int(round(window_s * rate))))
    power = np.convolve(high ** 2, window / window.sum(), mode="same")
    step = ENVELOPE_STEP * rate
    picks = np.minimum(np.round(np.arange(int(len(power) / step)) * step).astype(int), len(power) - 1)
    return 10 * np.log10(np.maximum(power[picks], FLOOR))


def with_noise_of(template: np.ndarray, target: np.ndarray) -> np.ndarray:
    """The template's mel power as if recorded where the recording was: scaled to its level (the
    loud frames, 95th percentile of frame power) plus its noise floor per band (5th percentile).

    A synthetic template has digital silence in its pauses and closures, which normalised log
    spectra make an extreme no recorded frame resembles; with the recording's noise added the
    two compare like for like (the recording's own frames are left as they are)."""
    gain = np.percentile(target.sum(axis=1), 95) / max(np.percentile(template.sum(axis=1), 95), FLOOR)
    return template * gain + np.percentile(target, 5, axis=0)


def delta(f: np.ndarray, span: int = DELTA_SPAN) -> np.ndarray:
    """The regression deltas over +-`span` frames, edges repeated: python_speech_features' `delta`
    (the same numbers), as one filter instead of its Python loop over frames."""
    weights = np.arange(-span, span + 1) / (2.0 * sum(i * i for i in range(1, span + 1)))
    return correlate1d(f, weights, axis=0, mode="nearest")


def pool(power: np.ndarray, factor: int) -> np.ndarray:
    """Frames `factor` times as far apart: the mean power of each run of `factor` frames."""
    n = len(power) // factor
    return power[:n * factor].reshape(n, factor, -1).mean(axis=1)


def normalise(f: np.ndarray) -> np.ndarray:
    """Zero mean, unit variance per coefficient over the utterance."""
    return (f - f.mean(axis=0)) / (f.std(axis=0) + 1e-8)


def path_features(power: np.ndarray) -> np.ndarray:
    """What the warping path compares: normalised log-mel spectra and their deltas."""
    f = normalise(np.log(power))
    return np.hstack([f, delta(f, DELTA_SPAN)])


def model_features(power: np.ndarray) -> np.ndarray:
    """What the phone models score: normalised cepstra (decorrelated, so diagonal Gaussians fit)
    with deltas and delta-deltas."""
    c = normalise(dct(np.log(power), type=2, axis=1, norm="ortho")[:, :CEPSTRA])
    d = delta(c, DELTA_SPAN)
    return np.hstack([c, d, delta(d, DELTA_SPAN)])


def distances(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Euclidean distance between every row of `a` and every row of `b` (scipy's `cdist`, through
    one matrix product: four times faster on these sizes)."""
    square = (a ** 2).sum(axis=1)[:, None] + (b ** 2).sum(axis=1)[None, :] - 2.0 * (a @ b.T)
    return np.sqrt(np.maximum(square, 0.0))
