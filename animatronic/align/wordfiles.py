"""Word and character timing files from other engines, read into words `(start, end, text)`.

- ElevenLabs `with-timestamps` REST response: `alignment` and/or `normalized_alignment`, each
  `{characters, character_start_times_seconds, character_end_times_seconds}` (spaces and
  punctuation are characters too). The normalized one is used when present: it spells out what
  was spoken ("twenty three" for "23"), each word with its own times.
- ElevenLabs WebSocket messages, one JSON object per line or a JSON array of them: `alignment` /
  `normalizedAlignment` = `{chars, charStartTimesMs, charDurationsMs}` (also `charsDurationsMs`),
  times relative to each message's audio chunk. A chunk starts where its `audio` (base64) starts
  in the stream the chunks make together (chunks.py); without audio (or ffprobe) where the
  previous chunk's audio ends, or its last character.
- Whisper / faster-whisper (`segments[].words[]` with `word`, `start`, `end`; or a bare list of
  segments or of words) and WhisperX (`word_segments`, or `segments[].words[]`; a word it could
  not time, a number, has no `start`/`end`: `_fill_untimed` places it).
- CSV `start,end,word` (a header line naming those columns; `text` for `word` too; `label` is the
  phone timing CSV's, refused here).

Characters are grouped into words at whitespace. Times are checked as the phone timing readers
check theirs (timings/base.py): numbers, not negative, within MAX_TIME_S, never going backwards (a
file whose times go back is damaged or another file's: its words' order is the text, so sorting
them would say another sentence). A word squeezed to no time (zero-length, or cut to nothing by the
word after it) is kept, sharing the next word's span: dropping it would leave its /p b m/ unsaid.
Anything else is one TimingError naming the file.
"""

from __future__ import annotations

import base64
import csv
import io
import json
import math
import os
import re

from animatronic.errors import TimingError
from animatronic.inputs import read_bytes
from animatronic.timings.base import MAX_TIME_S

LIMIT = 256 * 2**20
#: Times this close are the same time (the files round to milliseconds or finer).
_EPSILON = 1e-6
#: A word file whose words last longer than this on the median is not in seconds: spoken words
#: last 0.2-0.6 s, the slowest drawl a couple of seconds.
MAX_MEDIAN_WORD = 5.0
#: Shorter than this a word has no time of its own (a millisecond: the output's resolution).
MIN_WORD = 0.001
Words = list[tuple[float, float, str]]
FORMATS = "an ElevenLabs with-timestamps JSON (REST or WebSocket messages), a Whisper/WhisperX word JSON, or a CSV start,end,word"


def read_words(path: str | os.PathLike[str]) -> Words:
    """The timed words of the file at `path`, in time order."""
    name = os.fspath(path)
    data = read_bytes(name, LIMIT)
    if len(data) > LIMIT:
        raise TimingError(f"{name}: larger than {LIMIT // 2**20} MB: not a word timing file")
    try:
        text = decode_text(data)
    except UnicodeDecodeError:
        raise TimingError(f"{name}: not a text file (not UTF-8): expected {FORMATS}") from None
    words = parse_words(text, name)
    if not words:
        raise TimingError(f"{name}: no timed words in it")
    durations = sorted(e - s for s, e, _ in words)
    if durations[len(durations) // 2] > MAX_MEDIAN_WORD:
        # Seconds are what every format here holds; a word list in milliseconds (a CSV made from
        # Polly's or Azure's word marks) read as seconds has each word last minutes.
        raise TimingError(f"{name}: its words last {durations[len(durations) // 2]:g} s each (the median): "
                          "no one speaks that slowly: are the times milliseconds? (seconds are read)")
    words = without_annotations(words)
    if not any(c.isalnum() for _, _, w in words for c in w):
        # (the front end would refuse it too, without naming the file)
        raise TimingError(f"{name}: its words are only punctuation or [bracketed] annotations: nothing to say")
    return words


def without_annotations(words: Words) -> Words:
    """The words less the bracketed annotations among them: Whisper's `[Music]`, `[BLANK_AUDIO]`,
    ElevenLabs' audio tags (`[laughs]`), subtitles' `[door slams]`. They are not said: read as
    words, the front end spelled them out ("left bracket music right bracket") over the music.
    Their spans are silence. A `[` never closed is no annotation: its words are kept."""
    out: Words = []
    k = 0
    while k < len(words):
        if words[k][2].lstrip("\"'“‘(").startswith("["):
            end = next((j for j in range(k, len(words)) if words[j][2].rstrip(".,;:!?\"'”’)").endswith("]")), None)
            if end is not None:
                k = end + 1
                continue
        out.append(words[k])
        k += 1
    return out


#: Keys only the word timing formats have: a JSON with none of them (Polly speech marks, Rhubarb's
#: mouth cues) is left to the phone timing readers.
_WORD_KEYS = re.compile(r'"(character_start_times_seconds|charStartTimesMs|word_segments|words|word)"\s*:'
                        # Whisper's default JSON (segments, no word times): its reader says what to do
                        r'|"segments"\s*:\s*\[')


def utf16(data: bytes) -> bool:
    """Whether `data` begins with UTF-16's byte-order mark (what Windows PowerShell's `>` writes:
    `whisper ... > words.json`)."""
    return data[:2] in (b"\xff\xfe", b"\xfe\xff")


def decode_text(data: bytes) -> str:
    """A word timing file's text: UTF-8 (a BOM allowed), or UTF-16 with its BOM."""
    return data.decode("utf-16") if utf16(data) else data.decode("utf-8-sig")


def looks_like_words(path: str | os.PathLike[str]) -> bool:
    """Whether the file at `path` is one of the word timing formats (else: audio, phone timings)."""
    return file_kind(path) == "words"


def file_kind(path: str | os.PathLike[str]) -> str | None:
    """"words" (a word timing format), "text" (other text: not audio) or None (binary: audio?)."""
    head = read_bytes(os.fspath(path), LIMIT)[:65536]
    if utf16(head):        # (a character cut at the end of the head does not matter to a sniff)
        text = head[:len(head) // 2 * 2].decode("utf-16", errors="replace")
    elif b"\0" in head:
        return None
    else:
        try:
            text = head.decode("utf-8-sig")
        except UnicodeDecodeError:
            try:   # a multi-byte character cut at the end of the head
                text = head[:-4].decode("utf-8-sig")
            except UnicodeDecodeError:
                return None
    kind = sniff(text)
    if kind == "json":
        return "words" if _WORD_KEYS.search(text) else "text"
    return "words" if kind == "csv" else "text"


def sniff(text: str) -> str | None:
    """'json' or 'csv' when `text` looks like a word timing file, else None (for the resolver)."""
    stripped = text.lstrip()
    if stripped[:1] in ("{", "["):
        return "json"
    first = stripped.splitlines()[0].lower() if stripped else ""
    names = [c.strip() for c in first.split(",")]
    if "start" in names and "end" in names and ({"word", "text"} & set(names)):
        return "csv"
    return None


def parse_words(text: str, name: str) -> Words:
    kind = sniff(text)
    if kind == "json":
        return _checked(_json(text, name), name)
    if kind == "csv" or "," in text:
        return _checked(_csv(text, name), name)
    raise TimingError(f"{name}: not a word timing file: expected {FORMATS}")


def embedded_audio(path: str | os.PathLike[str]) -> bytes | None:
    """The audio an ElevenLabs reply carries in itself (the REST response's `audio_base64`, the
    WebSocket messages' `audio` chunks in order), or None (no audio in it, or not such a file)."""
    name = os.fspath(path)
    try:
        doc = _load_json(decode_text(read_bytes(name, LIMIT)), name)
    except (TimingError, UnicodeDecodeError):
        return None
    messages = [doc] if isinstance(doc, dict) else doc if isinstance(doc, list) else []
    chunks = []
    for m in messages:
        b64 = m.get("audio_base64", m.get("audio")) if isinstance(m, dict) else None
        if isinstance(b64, str) and b64:
            try:
                chunks.append(base64.b64decode(b64, validate=False))
            except ValueError:
                return None
    return b"".join(chunks) or None


def _load_json(text: str, name: str):
    """A JSON document, or the list of JSON documents of a file with one per line."""
    try:
        try:
            return json.loads(text)
        except json.JSONDecodeError:
            docs = []
            for n, line in enumerate(text.splitlines(), start=1):
                if not line.strip():
                    continue
                try:
                    docs.append(json.loads(line))
                except json.JSONDecodeError as e:
                    raise TimingError(f"{name}:{n}: not valid JSON ({e.msg})") from None
            return docs
    except RecursionError:
        raise TimingError(f"{name}: not valid JSON (nested too deeply)") from None


def _json(text: str, name: str) -> Words:
    doc = _load_json(text, name)
    if isinstance(doc, dict):
        if _is_rest(doc):
            return _rest(doc, name)
        if _is_ws(doc):
            return _websocket([doc], name)
        if isinstance(doc.get("word_segments"), list) and doc["word_segments"]:
            return _whisper_words(doc["word_segments"], name)
        if isinstance(doc.get("segments"), list):
            return _whisper_segments(doc["segments"], name)
    elif isinstance(doc, list) and doc:
        if all(isinstance(m, dict) for m in doc):
            if any(_is_ws(m) for m in doc):
                return _websocket(doc, name)
            if all("words" in m for m in doc):
                return _whisper_segments(doc, name)
            if all("word" in m for m in doc):
                return _whisper_words(doc, name)
    raise TimingError(f"{name}: a JSON file that is none of the word timing formats: expected {FORMATS}")


def _is_rest(doc: dict) -> bool:
    return any(isinstance(doc.get(k), dict) and "characters" in doc[k] for k in ("normalized_alignment", "alignment"))


def _is_ws(doc: dict) -> bool:
    return any(isinstance(doc.get(k), dict) and "chars" in doc[k] for k in ("normalizedAlignment", "alignment"))


def _rest(doc: dict, name: str) -> Words:
    for key in ("normalized_alignment", "alignment"):
        a = doc.get(key)
        if isinstance(a, dict) and a.get("characters"):
            chars = a.get("characters")
            starts = a.get("character_start_times_seconds")
            ends = a.get("character_end_times_seconds")
            if not (isinstance(chars, list) and isinstance(starts, list) and isinstance(ends, list)
                    and len(chars) == len(starts) == len(ends)):
                raise TimingError(f"{name}: {key}: characters and their start and end times must be lists of "
                                  "the same length")
            return _group([(_char(c, name, key, n), _num(s, name, key), _num(e, name, key))
                           for n, (c, s, e) in enumerate(zip(chars, starts, ends), start=1)], name)
    raise TimingError(f"{name}: the ElevenLabs alignment has no characters")


def _websocket(messages: list[dict], name: str) -> Words:
    chars: list[tuple[str, float, float]] = []
    offset = 0.0
    from animatronic.align.chunks import audio_seconds, chunk_begins, decoded
    begins = chunk_begins([decoded(m.get("audio")) for m in messages])
    for n, m in enumerate(messages, start=1):
        if begins[n - 1] is not None:
            offset = begins[n - 1]
        where = f"{name}: message {n}"
        a = next((m[k] for k in ("normalizedAlignment", "alignment") if isinstance(m.get(k), dict)
                  and m[k].get("chars")), None)
        chunk_end = offset
        if a is not None:
            cs = a.get("chars")
            starts = a.get("charStartTimesMs")
            durs = a.get("charDurationsMs", a.get("charsDurationsMs"))
            if not (isinstance(cs, list) and isinstance(starts, list) and isinstance(durs, list)
                    and len(cs) == len(starts) == len(durs)):
                raise TimingError(f"{where}: chars, charStartTimesMs and charDurationsMs must be lists of the "
                                  "same length")
            for k, (c, s, d) in enumerate(zip(cs, starts, durs), start=1):
                s = _num(s, where, "charStartTimesMs", "ms") / 1000
                d = _num(d, where, "charDurationsMs", "ms") / 1000
                chars.append((_char(c, where, "chars", k), offset + s, offset + s + d))
                chunk_end = max(chunk_end, offset + s + d)
        audio = None if any(b is not None for b in begins) else audio_seconds(m.get("audio"))
        offset = offset + audio if audio is not None else chunk_end
    if not chars:
        raise TimingError(f"{name}: the ElevenLabs messages carry no alignment")
    return _group(chars, name)


def _char(value: object, where: str, key: str, n: int) -> str:
    """One of ElevenLabs' characters: a string (a null or a number is a damaged file, not a
    letter to say: `str(None)` would have been spoken as "None")."""
    if not isinstance(value, str):
        raise TimingError(f"{where}: {key}: character {n} is {json.dumps(value)}, not a string")
    return value


def _group(chars: list[tuple[str, float, float]], name: str) -> Words:
    words: Words = []
    current, start, end = "", None, None
    previous = 0.0
    for n, (c, s, e) in enumerate(chars, start=1):
        # ElevenLabs' characters come in the order spoken, their times never going back: a file
        # whose times do is damaged (or chunks put together out of order), and grouping it would
        # squeeze or reorder its words.
        if s < previous - _EPSILON:
            raise TimingError(f"{name}: character {n} ({c!r}) starts at {s:g} s, before the one before it "
                              f"({previous:g} s): the times go backwards")
        previous = s
        if c.isspace() or c == "":
            if current:
                words.append((start, end, current))
            current, start, end = "", None, None
            continue
        if not current:
            start = s
        current += c
        end = max(e, end if end is not None else e)
    if current:
        words.append((start, end, current))
    return words


def _whisper_segments(segments: list, name: str) -> Words:
    words = []
    for seg in segments:
        if isinstance(seg, dict) and isinstance(seg.get("words"), list):
            words.extend(seg["words"])
    if not words:
        raise TimingError(f"{name}: a Whisper JSON without word timestamps (transcribe with "
                          "word_timestamps=True)")
    return _whisper_words(words, name)


def _whisper_words(items: list, name: str) -> Words:
    raw: list[tuple[float | None, float | None, str]] = []
    for n, w in enumerate(items, start=1):
        if not isinstance(w, dict) or not isinstance(w.get("word", w.get("text")), str):
            raise TimingError(f"{name}: word {n}: expected an object with word, start and end")
        text = w.get("word", w.get("text")).strip()
        if not text:
            continue
        # null or NaN (what a pandas frame writes for a time it lacks) is a word with no time
        s, e = (None if _missing(w.get(k)) else w.get(k) for k in ("start", "end"))
        raw.append((None if s is None else _num(s, name, f"word {n} start"),
                    None if e is None else _num(e, name, f"word {n} end"), text))
    return _fill_untimed(raw)


def _missing(value: object) -> bool:
    return value is None or (isinstance(value, float) and math.isnan(value))


def _fill_untimed(raw: list[tuple[float | None, float | None, str]]) -> Words:
    """Timed words for Whisper's / WhisperX's words, some of which have no `start` or `end`.

    WhisperX leaves untimed the words its phone model has no letters for (numbers, symbols:
    "23", "%"), and its other words are timed tightly to the speech, so the gap between an untimed
    run's timed neighbours is where it was said: the run takes that gap, each word a share by its
    letters (what WhisperX users do with these words; sharing the previous word's span instead
    squeezed "paid twenty three" into "paid" and left the gap silent). A run with no such gap
    (its neighbours touch) joins the timed word before it (at the start: after it), so its phones
    are still said. Before the first and after the last timed word there is only one neighbour:
    the run takes the time the file's other words take on average, within the gap there is."""
    timed = [(s, e) for s, e, _ in raw if s is not None and e is not None and e > s]
    typical = sorted(e - s for s, e in timed)[len(timed) // 2] if timed else 0.0
    out: Words = []
    k = 0
    while k < len(raw):
        s, e, text = raw[k]
        if s is not None and e is not None:
            out.append((s, e, text))
            k += 1
            continue
        run_end = k
        while run_end < len(raw) and (raw[run_end][0] is None or raw[run_end][1] is None):
            run_end += 1
        run = raw[k:run_end]
        lo = out[-1][1] if out else None
        hi = raw[run_end][0] if run_end < len(raw) else None
        if run[0][0] is not None:          # a time a word of the run has bounds it
            lo = run[0][0] if lo is None else max(lo, run[0][0])
        if run[-1][1] is not None:
            hi = run[-1][1] if hi is None else min(hi, run[-1][1])
        if lo is None and hi is not None:
            lo = max(0.0, hi - typical * len(run))
        elif hi is None and lo is not None:
            hi = lo + typical * len(run)
        texts = [t for _, _, t in run]
        if lo is not None and hi is not None and hi - lo >= MIN_WORD * len(run):
            weights = [max(1, sum(c.isalnum() for c in t)) for t in texts]
            t = lo
            for n, (text, w) in enumerate(zip(texts, weights)):
                end = hi if n == len(run) - 1 else t + (hi - lo) * w / sum(weights)
                out.append((t, end, text))
                t = end
        elif out:                          # no gap: said with the word before
            ps, pe, pt = out[-1]
            out[-1] = (ps, pe, " ".join([pt] + texts))
        elif run_end < len(raw):           # at the start: said with the word after
            ns, ne, nt = raw[run_end]
            raw[run_end] = (ns, ne, " ".join(texts + [nt]))
        k = run_end
    return out


def _csv(text: str, name: str) -> Words:
    reader = csv.reader(io.StringIO(text, newline=""))
    header = None
    out: Words = []
    try:
        for row in reader:
            if not any(c.strip() for c in row):
                continue
            if header is None:
                names = [c.strip().lower() for c in row]
                col = next((c for c in ("word", "text") if c in names), None)
                if col is None and {"start", "end", "label"} <= set(names):
                    # The phone timing CSV (what `align` writes): its labels are phones, which
                    # read as words would be spelled out ("pau" said as "p ow"), as `plan` never does.
                    raise TimingError(f"{name}:{reader.line_num}: a phone timing CSV (start,end,label), not "
                                      "words: it plans as it is; a word CSV names its column word")
                if "start" not in names or "end" not in names or col is None:
                    raise TimingError(f"{name}:{reader.line_num}: a word CSV needs a header start,end,word")
                header = (names.index("start"), names.index("end"), names.index(col))
                continue
            if len(row) <= max(header):
                raise TimingError(f"{name}:{reader.line_num}: row has {len(row)} fields (truncated?)")
            where = f"{name}:{reader.line_num}"
            s, e = _num(row[header[0]].strip(), where, "start"), _num(row[header[1]].strip(), where, "end")
            word = row[header[2]].strip()
            if word:
                out.append((s, e, word))
    except csv.Error as e:
        raise TimingError(f"{name}:{reader.line_num}: malformed CSV: {e}") from None
    return out


def _num(value: object, where: str, what: str, unit: str = "seconds") -> float:
    """`value` as a time (0 or more, finite, at most MAX_TIME_S), or a TimingError naming `what`
    and its `unit`."""
    if isinstance(value, bool):         # JSON true/false: float() would take them as 1 and 0
        raise TimingError(f"{where}: {what}: {json.dumps(value)} is not a number")
    try:
        x = float(value)        # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise TimingError(f"{where}: {what}: {value!r} is not a number") from None
    if not math.isfinite(x) or x < 0:
        raise TimingError(f"{where}: {what}: {value!r} is not a time in {unit}")
    seconds = x / 1000 if unit == "ms" else x
    if seconds > MAX_TIME_S:
        # as the phone timing readers: a time no speech has (milliseconds in a seconds column?)
        raise TimingError(f"{where}: {what}: {value!r} {unit} is beyond {MAX_TIME_S / 3600:g} hours: not a "
                          "speech timing (wrong unit?)")
    return x


def _checked(words: Words, name: str) -> Words:
    """The words in the file's order, which must be time order, each with end >= start; an
    overlap is trimmed to where the next word begins (Whisper's words overlap by a few ms), and a
    word left with no time shares the span of the word after it (the last: the one before)."""
    previous = None
    for n, (s, e, w) in enumerate(words, start=1):
        if e < s:
            raise TimingError(f"{name}: word {w!r} ends ({e:g} s) before it starts ({s:g} s)")
        if previous is not None and s < previous[0] - _EPSILON:
            raise TimingError(f"{name}: word {n} ({w!r}) starts at {s:g} s, before word {n - 1} "
                              f"({previous[2]!r}, {previous[0]:g} s): the words must be in time order")
        previous = (s, e, w)
    out: Words = []
    pending: list[tuple[float, str]] = []      # words with no time, waiting for the next one
    for k, (s, e, w) in enumerate(words):
        if k + 1 < len(words):
            e = min(e, max(s, words[k + 1][0]))
        if e - s < MIN_WORD:
            pending.append((s, w))
            continue
        if pending:
            s, w = pending[0][0], " ".join([p for _, p in pending] + [w])
            pending = []
        out.append((s, e, w))
    if pending:
        if out:
            ps, pe, pw = out[-1]
            out[-1] = (ps, max(pe, max(p for p, _ in pending)), " ".join([pw] + [p for _, p in pending]))
        else:
            raise TimingError(f"{name}: its words have no duration (each ends where it starts)")
    return out
