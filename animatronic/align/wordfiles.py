"""Word and character timing files from other engines, read into words `(start, end, text)`.

- ElevenLabs `with-timestamps` REST response: `alignment` and/or `normalized_alignment`, each
  `{characters, character_start_times_seconds, character_end_times_seconds}` (spaces and
  punctuation are characters too). The normalized one is used when present: it spells out what
  was spoken ("twenty three" for "23"), each word with its own times.
- ElevenLabs WebSocket messages, one JSON object per line or a JSON array of them: `alignment` /
  `normalizedAlignment` = `{chars, charStartTimesMs, charDurationsMs}` (also `charsDurationsMs`),
  times relative to each message's audio chunk. A chunk starts where the previous chunk's audio
  ends: its `audio` (base64) decoded gives that length; a message without audio is taken to end
  with its last character.
- Whisper / faster-whisper (`segments[].words[]` with `word`, `start`, `end`; or a bare list of
  segments or of words) and WhisperX (`word_segments`, or `segments[].words[]`; a word it could
  not time, a number, has no `start`/`end` and shares its neighbour's span).
- CSV `start,end,word` (a header line naming those columns; `label` or `text` for `word` too).

Characters are grouped into words at whitespace. Anything else is one TimingError naming the file.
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

LIMIT = 256 * 2**20
Words = list[tuple[float, float, str]]
FORMATS = "an ElevenLabs with-timestamps JSON (REST or WebSocket messages), a Whisper/WhisperX word JSON, or a CSV start,end,word"


def read_words(path: str | os.PathLike[str]) -> Words:
    """The timed words of the file at `path`, in time order."""
    name = os.fspath(path)
    data = read_bytes(name, LIMIT)
    if len(data) > LIMIT:
        raise TimingError(f"{name}: larger than {LIMIT // 2**20} MB: not a word timing file")
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise TimingError(f"{name}: not a text file (not UTF-8): expected {FORMATS}") from None
    words = parse_words(text, name)
    if not words:
        raise TimingError(f"{name}: no timed words in it")
    return words


#: Keys only the word timing formats have: a JSON with none of them (Polly speech marks, Rhubarb's
#: mouth cues) is left to the phone timing readers.
_WORD_KEYS = re.compile(r'"(character_start_times_seconds|charStartTimesMs|word_segments|words|word)"\s*:')


def looks_like_words(path: str | os.PathLike[str]) -> bool:
    """Whether the file at `path` is one of the word timing formats (else: audio, phone timings)."""
    return file_kind(path) == "words"


def file_kind(path: str | os.PathLike[str]) -> str | None:
    """"words" (a word timing format), "text" (other text: not audio) or None (binary: audio?)."""
    head = read_bytes(os.fspath(path), LIMIT)[:65536]
    if b"\0" in head:
        return None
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
        doc = _load_json(read_bytes(name, LIMIT).decode("utf-8-sig"), name)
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
            return _group([(str(c), _num(s, name, key), _num(e, name, key)) for c, s, e in zip(chars, starts, ends)])
    raise TimingError(f"{name}: the ElevenLabs alignment has no characters")


def _websocket(messages: list[dict], name: str) -> Words:
    chars: list[tuple[str, float, float]] = []
    offset = 0.0
    for n, m in enumerate(messages, start=1):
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
            for c, s, d in zip(cs, starts, durs):
                s = _num(s, where, "charStartTimesMs", "ms") / 1000
                d = _num(d, where, "charDurationsMs", "ms") / 1000
                chars.append((str(c), offset + s, offset + s + d))
                chunk_end = max(chunk_end, offset + s + d)
        audio = _audio_seconds(m.get("audio"))
        offset = offset + audio if audio is not None else chunk_end
    if not chars:
        raise TimingError(f"{name}: the ElevenLabs messages carry no alignment")
    return _group(chars)


def _audio_seconds(b64: object) -> float | None:
    """The length of a message's base64 audio chunk (MP3 or PCM as ElevenLabs sends), or None."""
    if not isinstance(b64, str) or not b64:
        return None
    try:
        import soundfile
        raw = base64.b64decode(b64, validate=False)
        info = soundfile.info(io.BytesIO(raw))
        return info.frames / info.samplerate if info.samplerate else None
    except Exception:      # not decodable on its own (raw PCM, a damaged chunk): use the characters
        return None


def _group(chars: list[tuple[str, float, float]]) -> Words:
    words: Words = []
    current, start, end = "", None, None
    for c, s, e in chars:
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
        s, e = w.get("start"), w.get("end")
        raw.append((None if s is None else _num(s, name, f"word {n} start"),
                    None if e is None else _num(e, name, f"word {n} end"), text))
    # WhisperX leaves words it cannot align (numbers) untimed: each joins the timed word before
    # it (or, at the start, the first timed word), sharing that word's span.
    out: Words = []
    leading: list[str] = []
    for s, e, text in raw:
        if s is None or e is None:
            if out:
                ps, pe, pt = out[-1]
                out[-1] = (ps, pe, f"{pt} {text}")
            else:
                leading.append(text)
            continue
        if leading:
            text, leading = " ".join(leading + [text]), []
        out.append((s, e, text))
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
                col = next((c for c in ("word", "text", "label") if c in names), None)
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
    """`value` as a time (0 or more, finite), or a TimingError naming `what` and its `unit`."""
    try:
        x = float(value)        # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise TimingError(f"{where}: {what}: {value!r} is not a number") from None
    if not math.isfinite(x) or x < 0:
        raise TimingError(f"{where}: {what}: {value!r} is not a time in {unit}")
    return x


def _checked(words: Words, name: str) -> Words:
    """Words in time order, each with end >= start; overlaps trimmed to where the next begins."""
    for s, e, w in words:
        if e < s:
            raise TimingError(f"{name}: word {w!r} ends ({e:g} s) before it starts ({s:g} s)")
    words = sorted(words, key=lambda w: w[0])
    out: Words = []
    for s, e, w in words:
        if out and s < out[-1][1]:
            ps, pe, pw = out[-1]
            out[-1] = (ps, max(ps, s), pw)
        out.append((s, e, w))
    return out
