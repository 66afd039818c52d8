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

#: Phone classes of the English (Festival "radio") set, by how far the jaw opens for them. Diphthongs
#: by their onset, glides with the vowel they glide from, /hh hv/ (shaped by their neighbours) with
#: the consonants; every phoneme not named here but the silence is a consonant.
OPEN_VOWELS = ("aa", "ae", "ao", "aw", "ay", "oy")
MID_VOWELS = ("ah", "eh", "ey", "ax", "axr", "er", "ow")
CLOSE_VOWELS = ("ih", "iy", "uh", "uw", "y", "w")
#: Jaw targets (JO, mm of the parameter file) per class: open vowels at least the mapped /aa/
#: (14.05, the least open of the mapped open vowels) and at most 24 (a fifth beyond the widest
#: mapped vowel, /ae/'s 19.85); mid vowels 9 to 14; close vowels and consonants at most the mapped
#: /iy/'s 12.3 (the most open close vowel). So no consonant's or close vowel's jaw is above an
#: open vowel's, whatever the data say (docs/fit.md, "Plausible targets").
JAW_BOX = {"open": (14.0, 24.0), "mid": (9.0, 14.0), "close": (0.0, 12.3), "consonant": (0.0, 12.3)}
#: Lip heights (ULO, LLO) of every phoneme but the closures: from contact (only a closure presses the
#: lips together) to the mapped set's largest (ULO 5.92, LLO 10.52 mm: /ae eh/) for close vowels and
#: consonants, whose lips part as the jaw lets them, and 1.5 times that for open and mid vowels,
#: which part them at least about half as far as the mapped set's least open such vowel does
#: (ULO 1.5, LLO 3 mm), since no one says /a/ with the lips together.
LIP_BOX = {"ULO": (0.0, 5.92), "LLO": (0.0, 10.52)}
VOWEL_LIP_BOX = {"ULO": (1.5, 8.9), "LLO": (3.0, 15.8)}


#: Phonological classes whose targets share a shift (Options.target_classes; docs/fit.md, "Classes"):
#: lip aperture by place and rounding, the jaw by vowel height and, for consonants, by whether the
#: tongue tip or blade makes the constriction (coronals: the jaw carries the tongue tip up to the
#: ridge) or not. The closures' lip targets are kept (keep_closures) and are in no lip class.
ROUNDED = ("uw", "uh", "w", "ow", "oy", "ao", "r", "sh", "zh", "ch", "jh")   # English /r/ and postalveolars round
FRONT = ("iy", "ih", "ey", "eh", "ae", "y")
CENTRAL = ("aa", "ah", "ax", "axr", "er", "aw", "ay")
CORONAL = ("t", "d", "dx", "s", "z", "n", "en", "nx", "l", "el", "th", "dh")
DORSAL = ("k", "g", "ng", "hh", "hv")
POSTALVEOLAR = ("ch", "jh", "sh", "zh")
#: Consonants whose jaw follows the neighbouring vowels (Keating, Lindblom, Lubker and Kreiman
#: 1994, "Variability in jaw height for segments in English and Swedish VCVs", J. Phonetics 22:
#: much of a consonant's jaw height is set by the vowels around it, least for the alveolars, most
#: for /h/): labials, velars, /h/ and /r/. On the jaw they get the ordinary dominance shape (the
#: closures' Table 2 values were measured on the lips, which do close them) and alpha JAW_ALPHA.
JAW_FOLLOWERS = ("p", "b", "m", "em", "f", "v", "k", "g", "ng", "hh", "hv", "r")
#: Their jaw dominance weight: chosen by the leave-one-recording-out score (docs/performance.md).
JAW_ALPHA = 0.1


#: The lips' resistance of every phone but the closures (which have 1 already): 1, so that on the
#: lip aperture a phone's influence ends at its neighbours' target instants, at any speech rate
#: (docs/model.md, "Temporal resistance"), instead of the paper's starting value 0.97, under which
#: a chain of phones passes each one's influence on to the next closure. Chosen by the
#: leave-one-recording-out score among 0-1 (docs/performance.md); the protrusion and the mouth
#: corners keep 0.97 (lip rounding anticipates across several consonants).
LIP_RESISTANCE = 1.0
LIP_CHANNELS = ("ULO", "LLO")


def local_lips(ps: ParamSet, resistance: float = LIP_RESISTANCE) -> ParamSet:
    """`ps` with every phoneme's resistance on the lips' heights (LIP_CHANNELS) `resistance`, the
    silence and the closures as they are."""
    from animatronic.engine.params import IDX

    table = ps.table.copy()
    for p, ph in enumerate(ps.phonemes):
        if ph != ps.silence and ps.closure_kind(ph) is None:
            for ch in LIP_CHANNELS:
                table[IDX["resistance"], p, ps.channels.index(ch)] = resistance
    return ps.with_table(table)


def target_classes(ps: ParamSet) -> tuple[tuple[str, tuple[str, ...]], ...]:
    """(channel, phonemes) of every class of `ps` (Options.target_classes)."""
    vowels = {k: tuple(p for p in ps.phonemes if p != ps.silence and phone_class(p) == k)
              for k in ("open", "mid", "close")}
    lips = [(ch, g) for g in (ROUNDED, FRONT, CENTRAL, CORONAL, DORSAL) for ch in ("ULO", "LLO")]
    jaw = [("JO", vowels["open"]), ("JO", vowels["mid"]), ("JO", vowels["close"]),
           ("JO", CORONAL + POSTALVEOLAR), ("JO", JAW_FOLLOWERS)]
    return tuple((ch, tuple(p for p in g if p in ps.phonemes)) for ch, g in lips + jaw)


def jaw_followers(ps: ParamSet, alpha: float = JAW_ALPHA) -> ParamSet:
    """`ps` with JAW_FOLLOWERS' jaw dominance the ordinary one (the file's defaults: theta 15, c 1,
    resistance 0.97, no shape) at weight `alpha`; their lips as they are."""
    from animatronic.engine.params import DEFAULTS, IDX

    table = ps.table.copy()
    jo = ps.channels.index("JO")
    plain = {**{k: DEFAULTS[k] for k in ("theta_bw", "theta_fw", "c_bw", "c_fw", "beta_bw", "beta_fw",
                                        "p_bw", "p_fw")}, "resistance": 0.97, "alpha": alpha}
    for ph in JAW_FOLLOWERS:
        if ph in ps.phonemes:
            for coef, v in plain.items():
                table[IDX[coef], ps.phonemes.index(ph), jo] = v
    return ps.with_table(table)


def phone_class(ph: str) -> str:
    return ("open" if ph in OPEN_VOWELS else "mid" if ph in MID_VOWELS
            else "close" if ph in CLOSE_VOWELS else "consonant")


def target_boxes(ps: ParamSet) -> tuple[tuple[str, str, float, float], ...]:
    """(phoneme, channel, lo, hi) of every phoneme of `ps` but the silence: JAW_BOX by class, LIP_BOX."""
    out = []
    for ph in ps.phonemes:
        if ph == ps.silence:
            continue
        out.append((ph, "JO", *JAW_BOX[phone_class(ph)]))
        lips = VOWEL_LIP_BOX if phone_class(ph) in ("open", "mid") else LIP_BOX
        out += [(ph, ch, lo, hi) for ch, (lo, hi) in lips.items()]
    return tuple(out)


def plausible_start(ps: ParamSet) -> ParamSet:
    """`ps` with every target of CHANNELS clipped into its box (target_boxes), closures' lips as they
    are: the start of the fit, and the value of every phoneme the fit does not move. The mapped
    set has consonants above the open vowels (/l/ 18.08, /k g n ng/ 13.56 against /aa/ 14.05)."""
    from animatronic.engine.params import IDX

    closures = set(ps.closures)
    table = ps.table.copy()
    for ph, ch, lo, hi in target_boxes(ps):
        if ch != "JO" and ph in closures:
            continue
        p, c = ps.phonemes.index(ph), ps.channels.index(ch)
        table[IDX["target"], p, c] = np.clip(table[IDX["target"], p, c], lo, hi)
    return ps.with_table(table)


#: The options of the shipped English fit (`animatronic fit --channels ULO,LLO,JO --normalise
#: --prior 0.01 --lead 0.01 --keep-closures --speech-only --free target --bound target=0:
#: --max-evaluations 300`, with the guards below, which only this module sets): per-phone targets
#: of the lips' heights and the jaw inside their class's box (target_boxes), each speaker's offset
#: within 4 mm of its tightest posture and gain within 0.5-2 (speakers.py, "Bounds"), a phoneme
#: with fewer than 10 frames (0.1 s) of evidence kept at its start, and the prior of one seen in n
#: frames sqrt(1 + 30/n) times the others'; the closure phones' dominance and lip targets kept
#: (Table 2), pauses out of the fit, the movement 10 ms ahead of the phone timings. The prior's
#: weight, the lead and the guards' numbers are those with the best mean of the
#: leave-one-recording-out r of lips and jaw (docs/performance.md).
SENTENCE_FIT = Options(free="target", normalise=True, prior=1e-3, keep_closures=True, speech_only=True,
                       max_evaluations=300, ftol=1e-6, lead=0.01, bounds=("target=0:",), min_frames=5,
                       thin_frames=30.0, gain_range=(0.5, 2.0), offset_margin=2.0)
#: Why the normalisation's bounds (SENTENCE_FIT.gain_range, offset_margin), as en.yaml's header says it.
GAIN_NOTE = ("adult speakers' lip and jaw movements differ in size by well under a factor of two; "
             "the model's contact and rest are the tightest posture of every speaker")
#: The channels fitted: the lips' heights and the jaw. The lips' protrusion (ULP, LLP) is recorded
#: too, but its real range is many times the mapped set's (the speakers' gains ran to their bounds,
#: x0.02 to x50): a scale the normalisation cannot tell from the targets, so it stays as mapped.
CHANNELS = ["ULO", "LLO", "JO"]
#: A recording informs the targets only if it speaks at least this many phones: the X-ray microbeam
#: /sa/ series has two, which its speaker's offset and gain alone fit whatever the two targets are.
MIN_PHONES = 4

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


def informs_targets(rec: Recording) -> bool:
    """Whether the recording speaks MIN_PHONES phones (not counting the silence)."""
    labels = {s.label for s in rec.token.segments} - {"pau", "sp", "sil", "h#", "#", "_", "SIL", "brth"}
    return len(labels) >= MIN_PHONES


def fit(recordings: list[Recording], init: ParamSet, options: Options = SENTENCE_FIT, progress=None,
        plausible: bool = True, jaw_alpha: float | None = JAW_ALPHA, classes: bool = True,
        lip_resistance: float | None = LIP_RESISTANCE):
    """The FitOutcome of the sentence fit on these recordings (the fitted set has options.lead); with
    `plausible`, from init's plausible_start, every target inside its box (target_boxes); with
    `jaw_alpha`, JAW_FOLLOWERS' jaw dominance plain at that weight (jaw_followers); with
    `lip_resistance`, every phone's resistance on the lips that (local_lips); with `classes`,
    the targets tied through target_classes. Recordings that do not inform targets
    (informs_targets) are left out of it."""
    from dataclasses import replace

    from animatronic.fit.pipeline import fit_prepared, with_lead

    init = with_lead(init, options.lead)
    if jaw_alpha is not None:
        init = jaw_followers(init, jaw_alpha)
    if lip_resistance is not None:
        init = local_lips(init, lip_resistance)
    if classes and not options.target_classes:
        options = replace(options, target_classes=target_classes(init))
    if plausible:
        init = plausible_start(init)
        options = replace(options, target_boxes=target_boxes(init))
    used = [r for r in recordings if informs_targets(r)]
    if not used:
        raise ConfigError("no recording speaks enough phones to fit targets on")
    return fit_prepared(init, CHANNELS, fit_tokens(used, init, options), [], options, [], progress)
