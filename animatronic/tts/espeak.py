"""espeak-ng, the second TTS: phoneme events with their audio positions, through the C library.

    segments = synthesize("Il papà mangia.", lang="it", speed=1.0, wav_path="o.wav")

The library (libespeak-ng.so.1, via ctypes; struct layout from speak_lib.h) runs synchronously
with phoneme events enabled: the callback receives the audio samples and `espeakEVENT_PHONEME`
events, whose `id.string` holds the phoneme mnemonic and `sample` the sample index at which it
starts (`audio_position` is the same instant rounded to whole ms; the sample index is used for its
precision). A phoneme lasts until the next one starts; the last one ends with the audio; the
few ms of silence before the first phoneme are a pause `_`, so the timeline starts at 0.

Stress: the events carry no stress, so the same text goes through `espeak_TextToPhonemes`, whose
output marks primary stress with `'`; when its phoneme sequence equals the events' (pauses
aside), each primary-stressed phoneme's label gets a `'` prefix (`'a`). If the two ever
disagree, the labels stay unstressed rather than guessing.

Returned segments are MAPPED to the shipped parameter set's labels through the `espeak-it` /
`espeak-en` phone set (config/phonesets/); `raw=True` returns espeak's own labels instead
(then `map_labels(segments, phoneset=phoneset_for(lang))` does the mapping). Pauses (`_`, `_:`)
map to the set's silence label. espeak runs in-process, one synthesis at a time (a lock: the
library keeps global state). A word espeak reads in another language (`(en)jazz(it)`) comes with
language-switch events, which are dropped; its phonemes map through the same phone set, and
any the set does not know get the set's `by_type` label for their phoneme type. `timeout` and `voice` are accepted for symmetry with Festival —
`voice` picks an espeak-ng voice name instead of `lang` (e.g. "it", "en-us", "en-gb").
"""

from __future__ import annotations

import ctypes
import os
import re
import threading
from collections.abc import Sequence
from ctypes import CFUNCTYPE, POINTER, byref, c_char, c_char_p, c_int, c_short, c_size_t, c_uint, c_void_p

from animatronic.errors import ConfigError, TTSError
from animatronic.segments import Segment
from animatronic.timings.base import finish
from animatronic.tts.text import checked_text
from animatronic.tts.wav import write_pcm16

LIBRARY = "libespeak-ng.so.1"
PHONESET_FOR_LANG = {"it": "espeak-it", "en": "espeak-en"}
VOICE_FOR_LANG = {"it": "it", "en": "en-us"}
NORMAL_RATE_WPM = 175          # espeakRATE_NORMAL
RATE_RANGE_WPM = (80, 450)     # espeakRATE_MINIMUM, espeakRATE_MAXIMUM
STRESS_MARK = "'"

# speak_lib.h constants
_AUDIO_OUTPUT_SYNCHRONOUS = 2
_INITIALIZE_PHONEME_EVENTS = 0x0001
_INITIALIZE_DONT_EXIT = 0x8000
_EVENT_LIST_TERMINATED = 0
_EVENT_PHONEME = 7
_POS_CHARACTER = 1
_CHARS_UTF8 = 1
_RATE = 1
_EE_OK = 0


class _EventId(ctypes.Union):
    _fields_ = [("number", c_int), ("name", c_char_p), ("string", c_char * 8)]


class _Event(ctypes.Structure):
    """espeak_EVENT (speak_lib.h)."""
    _fields_ = [("type", c_int), ("unique_identifier", c_uint), ("text_position", c_int),
                ("length", c_int), ("audio_position", c_int), ("sample", c_int),
                ("user_data", c_void_p), ("id", _EventId)]


_Callback = CFUNCTYPE(c_int, POINTER(c_short), c_int, POINTER(_Event))
_lock = threading.Lock()
_state: dict = {}


def phoneset_for(lang: str) -> str:
    return PHONESET_FOR_LANG[lang]


def synthesize(text: str, lang: str = "it", speed: float = 1.0,
               wav_path: str | os.PathLike[str] | None = None, voice: str | None = None,
               timeout: float | None = None, raw: bool = False,
               fallback: str | None = None) -> list[Segment]:
    """Speak `text`; write the WAV (22050 Hz) to `wav_path` if given; return mapped segments
    (`fallback`: the label for a phoneme the phone set does not map, instead of an error)."""
    if lang not in PHONESET_FOR_LANG:
        raise ConfigError(f"--lang: the espeak-ng phone maps cover {', '.join(PHONESET_FOR_LANG)}, "
                          f"not {lang!r}")
    rate_wpm = _rate_for(speed)
    text = checked_text(text)
    if not text.strip():
        raise TTSError("nothing to say: the text is empty")
    with _lock:
        lib, sample_rate = _library()
        name = voice or VOICE_FOR_LANG[lang]
        if lib.espeak_SetVoiceByName(name.encode()) != _EE_OK:
            raise TTSError(f"espeak-ng has no voice {name!r}: apt-get install espeak-ng-data")
        lib.espeak_SetParameter(_RATE, rate_wpm, 0)
        pcm, events, total = _synth(lib, text)
        stressed = _stress_sequence(lib, text)
    source = f"espeak-ng {name}"
    events, languages = _split_language_switches(events, name)
    relabel = None
    if not raw:
        from animatronic.timings.phonesets import load_phoneset
        relabel = _foreign_relabeller(languages, load_phoneset(PHONESET_FOR_LANG[lang]))
    segments = _segments(events, total, sample_rate, stressed, source, relabel)
    if wav_path is not None:
        write_pcm16(wav_path, pcm, sample_rate)
    if raw:
        return segments
    from animatronic.timings.phonesets import map_labels
    return map_labels(segments, phoneset=PHONESET_FOR_LANG[lang], fallback=fallback)


def _split_language_switches(events: list[tuple[int, str]], voice: str):
    """Drop espeak's language-switch events (`(en)`, `(it)`: a word it reads in another
    language) and return, per remaining event, the phoneme table it came from (None = the
    voice's own)."""
    own = voice.split("-")[0]
    current: str | None = None
    kept, languages = [], []
    for position, name in events:
        if name.startswith("(") and name.endswith(")"):
            code = name[1:-1]
            current = None if code.split("-")[0] == own else code
            continue
        kept.append((position, name))
        languages.append(current)
    return kept, languages


def _foreign_relabeller(languages: list[str | None], phoneset):
    """Phonemes of a switched-to language that the map does not know get the label the phone
    set's `by_type` gives their phoneme type (vowel, stop, ...; read from espeak's phontab)."""
    from animatronic.tts import phontab

    def relabel(index: int, label: str) -> str:
        table = languages[index]
        if table is None or phoneset.labels_for(label) is not None:
            return label
        bare = label.removeprefix(STRESS_MARK)
        try:
            kind = phontab.inventory(table).get(bare)
        except (FileNotFoundError, ValueError):
            kind = None
        return phoneset.by_type.get(kind or "vowel", label)

    return relabel


def _rate_for(speed: float) -> int:
    # The range is RATE_RANGE_WPM around NORMAL_RATE_WPM: animatronic.tts.SPEED_RANGES["espeak"].
    from animatronic.tts import check_speed
    lo, hi = RATE_RANGE_WPM
    return min(max(round(NORMAL_RATE_WPM * check_speed(speed, "espeak")), lo), hi)


def _library():
    """The loaded and initialised library, once per process; (lib, sample rate)."""
    if "lib" in _state:
        return _state["lib"], _state["rate"]
    try:
        lib = ctypes.CDLL(LIBRARY)
    except OSError:
        raise TTSError(f"the espeak-ng library ({LIBRARY}) is not installed: "
                       "apt-get install libespeak-ng1 espeak-ng-data") from None
    lib.espeak_Initialize.argtypes = [c_int, c_int, c_char_p, c_int]
    lib.espeak_Initialize.restype = c_int
    lib.espeak_SetSynthCallback.argtypes = [_Callback]
    lib.espeak_SetVoiceByName.argtypes = [c_char_p]
    lib.espeak_SetVoiceByName.restype = c_int
    lib.espeak_SetParameter.argtypes = [c_int, c_int, c_int]
    lib.espeak_Synth.argtypes = [c_void_p, c_size_t, c_uint, c_int, c_uint, c_uint, POINTER(c_uint), c_void_p]
    lib.espeak_Synth.restype = c_int
    lib.espeak_Synchronize.restype = c_int
    lib.espeak_TextToPhonemes.argtypes = [POINTER(c_void_p), c_int, c_int]
    lib.espeak_TextToPhonemes.restype = c_char_p
    rate = lib.espeak_Initialize(_AUDIO_OUTPUT_SYNCHRONOUS, 0, None,
                                 _INITIALIZE_PHONEME_EVENTS | _INITIALIZE_DONT_EXIT)
    if rate <= 0:
        raise TTSError("espeak-ng could not initialise (its data is missing?): "
                       "apt-get install espeak-ng-data")
    _state.update(lib=lib, rate=rate)
    return lib, rate


def _synth(lib, text: str) -> tuple[bytes, list[tuple[int, str]], int]:
    """(16-bit PCM, [(start sample, mnemonic)], total samples) for `text`."""
    chunks: list[bytes] = []
    events: list[tuple[int, str]] = []
    total = [0]

    def on_audio(wav, n, event_array) -> int:
        if n > 0 and wav:
            chunks.append(ctypes.string_at(wav, n * 2))
            total[0] += n
        i = 0
        while event_array[i].type != _EVENT_LIST_TERMINATED:
            event = event_array[i]
            if event.type == _EVENT_PHONEME:
                name = bytes(event.id.string).split(b"\0", 1)[0].decode("utf-8", "replace")
                position = event.sample if event.sample >= 0 else event.audio_position * _state["rate"] // 1000
                events.append((position, name))
            i += 1
        return 0

    callback = _Callback(on_audio)  # kept alive until synthesis is over
    lib.espeak_SetSynthCallback(callback)
    data = text.encode("utf-8") + b"\0"
    status = lib.espeak_Synth(data, len(data), 0, _POS_CHARACTER, 0, _CHARS_UTF8, None, None)
    lib.espeak_Synchronize()
    if status != _EE_OK:
        raise TTSError(f"espeak-ng synthesis failed (status {status})")
    return b"".join(chunks), events, total[0]


def phonemes(texts: Sequence[str], voice: str) -> list[list[str]]:
    """espeak-ng's phoneme mnemonics for each of `texts` said by `voice` (no audio: its lexicon and
    letter-to-sound rules), stress marks and pauses dropped. One voice switch for all of them
    (switching costs ~25 ms; each text then well under 1 ms). TTSError when the library or the
    voice is missing."""
    with _lock:
        lib, _ = _library()
        if lib.espeak_SetVoiceByName(voice.encode()) != _EE_OK:
            raise TTSError(f"espeak-ng has no voice {voice!r}: apt-get install espeak-ng-data")
        return [[name for name, _ in _stress_sequence(lib, checked_text(text))] for text in texts]


def _stress_sequence(lib, text: str) -> list[tuple[str, bool]]:
    """[(mnemonic, primary stress)] from espeak_TextToPhonemes, pauses excluded."""
    buffer = ctypes.create_string_buffer(text.encode("utf-8"))
    pointer = c_void_p(ctypes.addressof(buffer))
    out: list[tuple[str, bool]] = []
    separator = ord("|") << 8  # phonemes separated by `|`, words by spaces
    while pointer.value:
        result = lib.espeak_TextToPhonemes(byref(pointer), _CHARS_UTF8, separator)
        if not result:
            break
        for word in result.decode("utf-8", "replace").split():
            for token in word.split("|"):
                stressed = STRESS_MARK in token
                name = _SWITCH.sub("", token).translate(_STRESS_CHARS)
                if name and not _is_pause(name):
                    out.append((name, stressed))
    return out


# Stress and length marks in espeak_TextToPhonemes output; the events spell a geminate `k:`
# as plain `k`, so length marks are ignored when the two sequences are compared.
_STRESS_CHARS = str.maketrans("", "", "',%=")
_SWITCH = re.compile(r"\([a-z-]+\)")


def _is_pause(name: str) -> bool:
    return name.startswith("_") or name == "||"


def _same_phonemes(a: list[str], b: list[str]) -> bool:
    return [x.replace(":", "") for x in a] == [x.replace(":", "") for x in b]


def _segments(events: list[tuple[int, str]], total: int, rate: int,
              stressed: list[tuple[str, bool]], source: str, relabel=None) -> list[Segment]:
    spoken = [name for _, name in events if not _is_pause(name)]
    use_stress = _same_phonemes([name for name, _ in stressed], spoken)
    flags = iter(flag for _, flag in stressed) if use_stress else None
    segments = []
    if events and events[0][0] > 0:
        # The audio opens with a few ms of silence before the first phoneme: label it, so the
        # timeline starts at 0 like the audio does.
        segments.append(Segment("_", 0.0, events[0][0] / rate, source, None))
    for i, (start, name) in enumerate(events):
        end = events[i + 1][0] if i + 1 < len(events) else total
        label = name
        if flags is not None and not _is_pause(name) and next(flags):
            label = STRESS_MARK + name
        if relabel is not None:
            label = relabel(i, label)
        segments.append(Segment(label, start / rate, max(end, start) / rate, source, i + 1))
    # espeak-ng reports pauses it does not make (a phrase edge) as zero-length events.
    return finish(segments, source, droppable=lambda seg: True)
