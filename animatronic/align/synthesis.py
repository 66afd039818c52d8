"""Alignment by synthesis: phone timings of a recording in any language a shipped Festival voice speaks.

    phones, words = align_by_synthesis(samples, rate, "Il papà mangia la mela.", "it")

No acoustic model of Italian is packaged anywhere, but the project's own Festival voice can say
the text and knows exactly where each of its phones is. So (docs/align.md says why each step):

1. Festival speaks the text (synth_template): the template, with its phones and words.
2. The recording's clicks (spikes of a few ms louder than the vowels) are brought down to the
   level around them (clicks); both are framed every 5 ms into normalised log-mel spectra
   with deltas (synth_features).
3. Where the recording has little or no silence at an edge (audio trimmed to its speech), the
   template's edge pause is cut to match, by the two recordings' levels (synth_edges).
   A coarse path (synth_path, 20 ms, unconstrained) says where the recording's speech and pauses
   are: the template's pauses are made as long as the recording's (synth_pauses; a pause's end
   before a voiceless stop where the recording's silence ends) and its frames spaced so its
   speech lasts as long as the recording's (one global rate).
4. The fine path (dynamic time warping, Sakoe-Chiba slope constraint P=2: locally at most 3:2
   faster or slower than the global rate, so it cannot slide across a stretch of similar
   syllables) carries each template boundary to the recording.
5. The boundaries are refined on the recording's own spectra (synth_refine): phone models
   learnt from the recording as the path cut it, plus the template, and a Viterbi pass in
   which no bilabial is shorter than 2/3 of its template length at the global rate; a
   voiceless stop after a pause is released where the recording's level says speech starts.

A text the recording does not say has no good path: the path's mean frame distance, relative to
the mean distance between any two frames of the pair, is then far above what a match gives, and
the alignment is refused (TimingError) rather than made up. So are silent audio, a recording whose
speech cannot last as long as the text's, speech left inside a pause of the result, and a word
that either word check says is not there (synth_confidence: against the template's phones;
mapped_confidence: on the English acoustic model, its phones mapped to the model's).
"""

from __future__ import annotations

from typing import Callable

import numpy as np

# The numerical modules (dtw-python, scipy, python_speech_features: 0.2-0.5 s to import) are
# imported inside align_by_synthesis, after Festival has been started: it runs on the other core
# meanwhile. They are used through their modules (synth_path.fine_path, ...), which is also
# where benchmarks/bench_align_italian.py swaps a step out.
from animatronic.align.audio import SPEECH_IN_PAUSE, loud
from animatronic.align.synth_template import start_template, voices_for
from animatronic.errors import TimingError
from animatronic.segments import Segment

#: How much nearer (in mean frame distance, relative to that of all frame pairs) the text's path
#: must be than the path of the template played backwards (the same sounds in the wrong order),
#: or the text is not what the recording says. The distances themselves rise with the
#: recording's noise (a match scored 0.34-0.41 clean, 0.70-0.74 at 10 dB SNR, another sentence
#: 0.53-0.59 clean), so no bound on them holds; the backwards path rises with them. Measured
#: (docs/performance.md, "Alignment, Italian"): the right text at least 0.08 nearer at any SNR
#: down to 10 dB; another sentence at most 0.05 in noise, but up to 0.09 clean (a bound that
#: rose for clean audio refused right texts too).
MIN_GAIN = 0.07
SILENCE = {"it": "#", "en": "pau"}   # the voices' silence phone

#: Fine passes at most, and the change of rate below which another is not worth it.
RATE_PASSES = 2
RATE_TOLERANCE = 0.02

MIN_DURATION = 0.1   # s: four analysis windows; shorter holds no phone to align

#: The sample rate of the shipped Festival voices: the recording is framed for it while
#: Festival runs (and again, should a voice give another).
TEMPLATE_RATE = 16000

Progress = Callable[[float], None]


def align_by_synthesis(samples: np.ndarray, rate: int, text: str, lang: str, *,
                       progress: Progress | None = None, check: bool = True, edges_checked: bool = True
                       ) -> tuple[list[Segment], list[tuple[float, float, str]]]:
    """Phone segments (labels: the `lang` parameter set's phones) and word intervals
    (start, end, word) of the recording `samples` (mono) at `rate` Hz that says `text`. Not
    `check`: the match scores are not looked at (only a text no path can fit is refused). Not
    `edges_checked`: the text's first and last words are not looked at apart (synth_confidence's edge
    rules, the last word's score): English's second opinion (english.matches_by_synthesis),
    a whole-text match test, on voices the acoustic model fits badly."""
    report = progress or (lambda _fraction: None)
    samples = np.asarray(samples, dtype=np.float64).reshape(-1)
    duration = len(samples) / rate
    if duration < MIN_DURATION or not np.any(np.abs(samples) > 1e-4):
        raise TimingError("the audio is too short or silent: there is no speech to align the text to")
    pending = start_template(text, lang, voices_for(lang)[0])
    try:
        from animatronic.align import synth_features as F
        from animatronic.align import synth_path as P
        from animatronic.align import clicks, synth_edges, synth_pauses, synth_refine
        samples = clicks.declick(samples, rate)
        target_hop = F.effective_hop(F.HOP, rate)
        target_power = F.mel_power(samples, rate, min(rate, TEMPLATE_RATE) / 2)
    except BaseException:
        pending.cancel()
        raise
    template = pending.result()
    report(0.2)
    silence = SILENCE.get(lang, "#")
    top = min(rate, template.rate) / 2     # the band both recordings have
    if template.rate != TEMPLATE_RATE:
        target_power = F.mel_power(samples, rate, top)
    # The coarse pass pairs pauses with pauses: the template's digital silence made as noisy as
    # the recording's (the fine pass, measured, does better on the spectra as they are).
    noisy_template = F.with_noise_of(F.mel_power(template.samples, template.rate, top), target_power)
    # where each side's silence is (the template's noise is the recording's, so one floor for
    # both); a recording with little or no silence at an edge gets the template's edge pause
    # cut to match, before any path (synth_edges says why)
    floor = np.percentile(target_power, 5, axis=0)
    target_speech = synth_pauses.Speech.of(target_power, target_hop, floor)
    top_db = synth_edges.top_level(target_power)
    edged = synth_edges.fit_edges(
        template, synth_edges.sound(noisy_template, F.effective_hop(F.HOP, template.rate), floor, top_db),
        synth_edges.sound(target_power, target_hop, floor, top_db), duration, silence)
    if edged is not template:
        template = edged
        noisy_template = F.with_noise_of(F.mel_power(template.samples, template.rate, top), target_power)
    coarse = P.coarse_path(noisy_template, F.effective_hop(F.HOP, template.rate), target_power, target_hop)
    speech = [s for s in template.segments if s.label != silence] or template.segments
    r0, r1 = P.speech_span(coarse, speech[0].start, speech[-1].end)
    pauses = [0.5 * (s.start + s.end) for s in template.segments[1:-1] if s.label == silence]
    # a pause's end before a voiceless stop is taken from where the silence is (synth_pauses says why)
    speech_frames = (synth_pauses.Speech.of(noisy_template, F.effective_hop(F.HOP, template.rate), floor),
                     target_speech)
    template, moved = synth_pauses.fit_pauses(template, coarse, duration, silence, speech_frames)
    speech = [s for s in template.segments if s.label != silence] or template.segments
    template_speech = speech[-1].end - speech[0].start
    template_hop = F.effective_hop(F.HOP * P.global_rate(template_speech, r1 - r0), template.rate)
    labels = [s.label for s in template.segments]
    template_edges = np.array([0.0] + [s.end for s in template.segments])
    template_edges[-1] = max(template_edges[-1], len(template.samples) / template.rate)
    cuts = [(moved(t), r) for t, r in P.anchors(coarse, target_power, duration, pauses)]
    report(0.35)
    for _pass in range(RATE_PASSES):
        template_power = F.mel_power(template.samples, template.rate, top, template_hop)
        fine = P.fine_path(F.path_features(template_power), template_hop, F.path_features(target_power),
                           target_hop, cuts)
        # The fine path's own speech span: if it says another rate than the coarse one did,
        # frame the template again at that rate (the slope constraint works around it).
        f0, f1 = _recording_time(np.array([speech[0].start, speech[-1].end]), template_hop,
                                 fine.mapped, target_hop)
        new_hop = F.effective_hop(F.HOP * P.global_rate(template_speech, f1 - f0), template.rate)
        if abs(new_hop / template_hop - 1) < RATE_TOLERANCE:
            break
        template_hop = new_hop
    if check and fine.gain < MIN_GAIN:
        raise TimingError(f"the audio does not say the text: the text fits it hardly better than "
                          f"the same sounds backwards ({fine.gain:.3f} nearer, a match is at least "
                          f"{MIN_GAIN:.2f}); if the speaker pauses where the text has no punctuation, "
                          "a comma there lets the alignment follow")
    report(0.7)
    inner = _recording_time(template_edges[1:-1], template_hop, fine.mapped, target_hop)
    edges = np.concatenate([[0.0], np.clip(inner, 0.0, duration), [duration]])
    envelope = synth_refine.Envelope(F.envelope(samples, rate), F.ENVELOPE_STEP)
    edges = synth_refine.refine(edges, labels, F.model_features(target_power), target_hop,
                                F.model_features(template_power), template_edges, template_hop,
                                duration, silence, envelope)
    if check:
        _check_pauses(edges, labels, silence, target_power, target_hop)
        _check_words(F.path_features(template_power), template_hop, F.path_features(target_power),
                     target_hop, fine.mapped, template_edges, edges, template.words, target_power,
                     at_edges=edges_checked)
        if lang != "en":      # English has the acoustic model's own word check (confidence.py)
            _check_mapped(samples, rate, labels, edges, template.words)
    report(1.0)
    phones = [Segment(label, float(edges[i]), float(edges[i + 1])) for i, label in enumerate(labels)]
    words = [(float(edges[first]), float(edges[last + 1]), word) for word, first, last in template.words]
    return phones, words


def _recording_time(template_times: np.ndarray, template_hop: float, mapped: np.ndarray,
                    target_hop: float) -> np.ndarray:
    """The recording times the fine path pairs with `template_times`."""
    from animatronic.align.synth_features import WINDOW, frame_time
    frames = (template_times - WINDOW / 2) / template_hop
    return frame_time(np.interp(frames, np.arange(len(mapped)), mapped), target_hop)


def _check_words(template_feats: np.ndarray, template_hop: float, target_feats: np.ndarray,
                 target_hop: float, mapped: np.ndarray, template_edges: np.ndarray, edges: np.ndarray,
                 words: list[tuple[str, int, int]], target_power: np.ndarray, at_edges: bool = True) -> None:
    """TimingError naming the words of the text the recording does not seem to say: their
    frames far nearer other sounds of the template than the path's; or, at the text's first or
    last word (not `at_edges`: not looked at), its whole span so, its length squeezed past the
    slope constraint, or speech beyond it in the pause (synth_confidence.py's edge rules;
    `target_power`: the recording's mel power, for its level)."""
    from animatronic.align import synth_confidence as C
    distances: dict = {}
    level = 10 * np.log10(target_power.sum(axis=1))
    scores = C.word_scores(template_feats, template_hop, target_feats, target_hop, mapped,
                           template_edges, edges, words, distances_out=distances, judge_last=at_edges,
                           level_db=level)
    bad = C.unsaid(scores)

    def named(k: int) -> str:
        return f'"{words[k][0]}" (word {k + 1} of {len(words)})'

    if bad:
        listed = ", ".join(named(k) for k in bad[:5])
        raise TimingError(f"the audio does not seem to say {listed}: the text does not match the audio")
    if not at_edges:
        return
    evidence = C.edge_evidence(level, target_hop, template_hop, template_edges, edges, words,
                               distances["forced"], distances["free"])
    for edge, rule in C.unsaid_edges(evidence)[:1]:
        if rule != "loud":
            why = {"ratio": "its sounds are not there",
                   "squeezed": "it fits only squeezed past what the path allows"}[rule]
            raise TimingError(f"the audio does not seem to say {named(edge.k)} ({why}, at the "
                              f"{'start' if edge.side == 'first' else 'end'}): the text does not match the audio")
        where = "before" if edge.side == "first" else "after"
        raise TimingError(f"the audio seems to say more {where} {named(edge.k)} than the text does "
                          f"({edge.loud_run:.2f} s of speech in the pause {where} it): the text does not "
                          "match the audio")


def _check_mapped(samples: np.ndarray, rate: int, labels: list[str], edges: np.ndarray,
                  words: list[tuple[str, int, int]]) -> None:
    """TimingError naming the words the English acoustic model, on the phones mapped to its
    own, scores far below the recording's other words (mapped_confidence.py)."""
    from animatronic.align import mapped_confidence as M
    bad = M.unsaid(M.word_scores(samples, rate, labels, edges, words))
    if bad:
        listed = ", ".join(f'"{words[k][0]}" (word {k + 1} of {len(words)})' for k in bad[:5])
        raise TimingError(f"the audio does not seem to say {listed}: the text does not match the audio")


def _check_pauses(edges: np.ndarray, labels: list[str], silence: str, power: np.ndarray,
                  hop: float) -> None:
    """TimingError if a silence phone holds SPEECH_IN_PAUSE seconds of loud frames."""
    from animatronic.align.synth_features import WINDOW
    speech = loud(10 * np.log10(power.sum(axis=1)))
    for i, label in enumerate(labels):
        if label != silence:
            continue
        f0, f1 = (int(round((t - WINDOW / 2) / hop)) for t in (edges[i], edges[i + 1]))
        if speech[max(f0, 0):max(f1, 0)].sum() * hop >= SPEECH_IN_PAUSE:
            raise TimingError(f"the audio does not say the text: there is speech from "
                              f"{edges[i]:.2f} s to {edges[i + 1]:.2f} s where the text has none")
