"""The English sentence fit: real recordings in memory, the options the shipped set is fitted with,
and the speakers' own lip and jaw distances the fit is judged against.

Shared by `benchmarks/bench_lips.py`, `docs/fit/make_params_en.py` (which writes
config/params/en.yaml) and the tests, so that all three fit and judge the same way.

The judgement (docs/performance.md, "Lips against real speakers"): Pearson r, at zero lag, over
the frames inside speech segments, between

- the plan's lip aperture ULO + LLO and the distance between the upper- and lower-lip sensors, and
- the plan's jaw opening JO and the distance of the jaw sensor (lower incisor) from the upper
  incisor, the origin of all three formats' head frames (MOCHA-TIMIT: the upper-incisor coil's
  mean position, which moves less than 0.2 mm),

both in the midsagittal plane, the plan made from the recording's own reference phone timings.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from animatronic.errors import ConfigError
from animatronic.fit.corpus import Token
from animatronic.fit.pipeline import Options, pearson
from animatronic.fit.solve import FitToken
from animatronic.engine.params import ParamSet

#: The options of the shipped English fit (`animatronic fit --channels ULO,LLO,JO --normalise
#: --prior 0.003 --lead 0.01 --keep-closures --speech-only --free target --bound target=0:
#: --max-evaluations 300`): per-phone targets of the lips' heights and the jaw, none below
#: contact and rest (a phone that is not a closure does not press the lips together, and with each
#: speaker's offset free nothing else tells a recording without a bilabial where contact is),
#: each speaker's offset and gain, the closure phones' dominance and lip targets kept (Table 2),
#: pauses out of the fit, the movement 10 ms ahead of the phone timings. The prior's weight (of
#: 3e-4 to 3e-2) and the lead (of 0 to 40 ms) are those with the best mean of the
#: leave-one-recording-out r of lips and jaw (docs/performance.md). Freeing the dominance (theta)
#: or the anchor instead of a lead, or tying the phones of one initial class, scored lower held out.
SENTENCE_FIT = Options(free="target", normalise=True, prior=3e-3, keep_closures=True, speech_only=True,
                       max_evaluations=300, lead=0.01, bounds=("target=0:",))
#: The channels fitted: the lips' heights and the jaw. The lips' protrusion (ULP, LLP) is recorded
#: too, but its real range is many times the mapped set's (the speakers' gains ran to their bounds,
#: x0.02 to x50): a scale the normalisation cannot tell from the targets, so it stays as mapped.
CHANNELS = ["ULO", "LLO", "JO"]

KINDS = {".mat": "haskins", ".ema": "mocha", ".txy": "xrmb"}


@dataclass
class Recording:
    """One recording: its corpus token (all labels, every frame) and the judged distances (mm)."""

    name: str
    token: Token
    lips_mm: np.ndarray      # distance between the lip sensors, per frame of token.recording
    jaw_mm: np.ndarray       # distance of the jaw sensor from the upper incisor


def load_recording(path: str | os.PathLike[str]) -> Recording:
    """A recording of any of the three formats (by extension), imported as `animatronic import` does."""
    from animatronic.importers.common import lowpass_resample

    path = Path(path)
    kind = KINDS.get(path.suffix.lower())
    if kind is None:
        raise ConfigError(f"{path}: not a recording (.mat, .ema or .txy)")
    if kind == "haskins":
        from animatronic.importers.haskins import load_haskins as load, read_haskins as read
    elif kind == "mocha":
        from animatronic.importers.mocha import load_mocha as load, read_mocha as read
    else:
        from animatronic.importers.xrmb import load_xrmb as load, read_xrmb as read
    (tok,) = load(path)
    times, parts, _ = read(path)
    grid, res = lowpass_resample(times, parts, 100.0, 15.0)
    keep = np.isin(np.round(grid * 100), np.round(tok.recording.times * 100))
    res = res[keep]
    lips = np.hypot(*(res[:, 0:2] - res[:, 2:4]).T)
    jaw = np.hypot(res[:, 4], res[:, 5])
    token = Token(tok.name, tok.recording, tok.segments, path)
    return Recording(tok.name, token, lips, jaw)


def judged(rec: Recording, ps: ParamSet) -> tuple[float, float]:
    """(r lips, r jaw) of the plan of `ps` (its lead included) from the recording's timings
    (module docstring)."""
    from animatronic.engine.model import evaluate, resolve
    from animatronic.importers.common import speech_frames

    times = rec.token.recording.times
    f = evaluate(resolve(list(rec.token.segments), ps), ps, times)
    speech = speech_frames(times, rec.token.segments)
    ch = list(ps.channels)
    la = f[:, ch.index("ULO")] + f[:, ch.index("LLO")]
    return pearson(la[speech], rec.lips_mm[speech]), pearson(f[speech, ch.index("JO")], rec.jaw_mm[speech])


def fit_tokens(recordings: list[Recording], init: ParamSet, options: Options = SENTENCE_FIT) -> list[FitToken]:
    """The recordings as fit tokens of CHANNELS."""
    from animatronic.fit.pipeline import prepare

    return prepare([r.token for r in recordings], init, CHANNELS, options.speech_only)


def fit(recordings: list[Recording], init: ParamSet, options: Options = SENTENCE_FIT, progress=None):
    """The FitOutcome of the sentence fit on these recordings (the fitted set has options.lead)."""
    from animatronic.fit.pipeline import fit_prepared, with_lead

    init = with_lead(init, options.lead)
    return fit_prepared(init, CHANNELS, fit_tokens(recordings, init, options), [], options, [], progress)
