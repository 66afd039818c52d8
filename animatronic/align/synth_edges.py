"""Edge pauses of alignment by synthesis: the template's lead-in and tail cut to the recording's.

Festival opens every template with about 0.3 s of silence and ends it with about 0.4 s. A
recording often has none: a TTS reply trimmed to its speech, a take cut at its first word. The
pause fitting of synth_pauses cannot take that: it keeps MIN_KEPT of every pause and trusts the
coarse path (20 ms frames, no slope constraint), which pairs the template's silence with
whatever the recording starts with; the fine path, its local rate at most 3:2 off the global
one, then gave the first phones of the recording to the template's silence (measured,
docs/performance.md "Alignment, Italian", `--robustness`: 3 of 8 refused, the first word of
another 125 ms late with 20 ms of lead-in kept).

So before any path, each edge is read on the two recordings' own levels (a frame is sound when
it is QUIET_DB over the recording's noise floor, as synth_pauses.Speech has it, and within
RANGE_DB of the recording's loud frames). Where the recording's silent stretch at an edge is
shorter than EDGE_LEVEL, the template's edge pause is cut so that its own silent stretch there
(the pause plus any quiet part of the phone beside it) is as long as the recording's; where the
recording starts with sound it has none at all, and its first phone starts at 0; before a stop
(STOPS) all of it goes. Nothing is padded or made up: the output still covers the recording
from 0 to its end, and no timing comes from a frame it does not have. A longer edge silence is
left to synth_pauses as before, which fits it (the ordinary cases, 0.19-1 s of lead-in,
measured the same with this step).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from animatronic.align.synth_features import frame_time
from animatronic.align.synth_pauses import Speech
from animatronic.align.synth_refine import VOICELESS_CLOSURES
from animatronic.align.synth_template import Template
from animatronic.segments import Segment

#: s: an edge silence of the recording shorter than this is fitted here, on the levels. The
#: coarse path's fitting leaves differences under synth_pauses.MIN_CHANGE (0.15 s) alone and
#: keeps MIN_KEPT of every pause; below this bound that is what goes wrong, above it the
#: template's 0.3-0.4 s edge pauses are within the fine path's 3:2 reach or fitted by it.
EDGE_LEVEL = 0.15
#: dB below the recording's loud frames (95th percentile of frame level) under which a frame is
#: silence here whatever its noise floor. In clean audio the floor is digital and faint leftovers
#: of processing count as sound over it: a lp_diphone case at 100 dB SNR had 0.15 s at -63 dB
#: after its tail pause and was cut at its last sample by the floor alone (the right text then
#: refused); its silences lie -50 to -88 dB down, its first and last phones' loudest frames
#: +2.5 to -24 dB (an initial voiceless stop, its closure silence by nature, -49).
RANGE_DB = 40.0


#: Stops (Italian and English sets): their closure is silence, or a voice bar that one voice makes
#: loud enough to be sound and another not (lp_diphone's initial /b/ of "Bisogna" silent for
#: 30 ms, pc_diphone's voiced: that much pause was left before it and the /b/ missed). No level
#: tells a short edge silence from such a closure, so before a stop it all goes to the stop.
STOPS = VOICELESS_CLOSURES | frozenset({"b", "d", "g", "dz", "dZ", "jh"})


def sound(power: np.ndarray, hop: float, floor: np.ndarray, top_db: float) -> Speech:
    """The frames of a mel power spectrogram that are sound for the edges: QUIET_DB over the
    noise `floor` (synth_pauses.Speech) and within RANGE_DB of `top_db` (the recording's loud
    frames' level, dB; the template is scaled to the recording's level)."""
    level = 10 * np.log10(np.maximum(power.sum(axis=1), 1e-30))
    return Speech(Speech.of(power, hop, floor).loud & (level > top_db - RANGE_DB), hop)


def top_level(power: np.ndarray) -> float:
    """The level (dB) of a recording's loud frames: the 95th percentile of its frame levels."""
    return float(np.percentile(10 * np.log10(np.maximum(power.sum(axis=1), 1e-30)), 95))


def edge_silences(speech: Speech, duration: float) -> tuple[float, float]:
    """The silent stretch (s) at the start and at the end of a recording of `duration` s, by
    its `speech` frames (0 where its first or last frame is sound)."""
    n = len(speech.loud)
    if n == 0 or not speech.loud.any():
        return duration, duration
    first = int(np.argmax(speech.loud))
    last = n - 1 - int(np.argmax(speech.loud[::-1]))
    hop = speech.hop
    # a silent stretch ends half a hop before its first sound frame's middle (Speech.silent_run's edges)
    lead = 0.0 if first == 0 else float(frame_time(first, hop) - hop / 2)
    tail = 0.0 if last == n - 1 else float(duration - (frame_time(last, hop) + hop / 2))
    return max(lead, 0.0), max(tail, 0.0)


def fit_edges(template: Template, template_speech: Speech, target_speech: Speech, duration: float,
              silence: str) -> Template:
    """`template` with its opening and closing pause cut (see the module docstring) where the
    recording's silent stretch at that edge is under EDGE_LEVEL; a pause cut to nothing is
    dropped, with its segment (the words' phone indices follow)."""
    segs = template.segments
    if len(segs) < 2:
        return template
    t_duration = len(template.samples) / template.rate
    lead, tail = edge_silences(target_speech, duration)
    t_lead, t_tail = edge_silences(template_speech, t_duration)
    cut_start = cut_end = 0.0
    if segs[0].label == silence and lead < EDGE_LEVEL:
        pause = segs[0].end
        beside = max(min(t_lead, segs[1].end) - pause, 0.0)    # the first phone's own silence
        cut_start = pause if segs[1].label in STOPS else max(pause - max(lead - beside, 0.0), 0.0)
    if segs[-1].label == silence and tail < EDGE_LEVEL:
        pause = t_duration - segs[-1].start
        beside = max(min(t_tail, t_duration - segs[-2].start) - pause, 0.0)
        cut_end = max(pause - max(tail - beside, 0.0), 0.0)
    if cut_start == 0.0 and cut_end == 0.0:
        return template
    return _cut(template, cut_start, cut_end, silence)


def _cut(template: Template, cut_start: float, cut_end: float, silence: str) -> Template:
    rate = template.rate
    k0 = int(round(cut_start * rate))
    k1 = len(template.samples) - int(round(cut_end * rate))
    start, end = k0 / rate, k1 / rate
    segments = [Segment(s.label, min(max(s.start - start, 0.0), end - start),
                        min(max(s.end - start, 0.0), end - start)) for s in template.segments]
    first = 1 if segments[0].label == silence and segments[0].end <= 0.0 else 0
    last = len(segments) - (1 if segments[-1].label == silence and segments[-1].start >= end - start else 0)
    kept = segments[first:last]
    kept[-1] = Segment(kept[-1].label, kept[-1].start, end - start)
    words = [(w, a - first, b - first) for w, a, b in template.words]
    return replace(template, samples=template.samples[k0:k1], segments=kept, words=words)
