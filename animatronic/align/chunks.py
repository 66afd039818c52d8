"""Where each ElevenLabs WebSocket message's audio chunk begins in the reply's audio.

The messages' character times are relative to their own chunk of audio (docs/cli.md, "Word timing
files"), so each chunk's place in the whole is what turns them into the reply's times.
`chunk_begins` reads it from the stream the chunks make together; `audio_seconds` (one chunk's
decoded length) is the fallback when that cannot be read.
"""

from __future__ import annotations

import base64
import bisect
import io
import json
import shutil
import subprocess


def decoded(value: object) -> bytes | None:
    """A message's base64 `audio` as bytes (None: none, or not base64)."""
    if not isinstance(value, str) or not value:
        return None
    try:
        return base64.b64decode(value, validate=False)
    except ValueError:
        return None


#: ffprobe's time for listing the packets of a reply's audio (it reads ~1000x real time).
FFPROBE_TIMEOUT = 30.0


def chunk_begins(chunks: list[bytes | None]) -> list[float | None]:
    """Where each message's audio chunk begins in the reply's audio (all chunks joined), from the
    byte position and time of every packet in it (ffprobe); None for a message without audio, and
    for all when ffprobe is missing or reads no packets.

    The chunks are slices of one stream (MP3 by default), cut anywhere: a chunk alone does not
    decode (no header: libsndfile refuses it, and every chunk's time fell back to its last
    character, each chunk's trailing pause lost) or tells the whole stream's length (the first,
    with the stream's Xing header): the one place that knows is the stream itself. A chunk begins
    with the packet its first byte is in, less the stream's start (the encoder delay the decoder
    trims)."""
    if not any(chunks):
        return [None] * len(chunks)
    exe = shutil.which("ffprobe")
    if exe is None:
        return [None] * len(chunks)
    data = b"".join(c or b"" for c in chunks)
    try:
        done = subprocess.run([exe, "-v", "error", "-show_entries", "packet=pos,pts_time:stream=start_time",
                               "-of", "json", "-i", "pipe:0"], input=data, capture_output=True,
                              timeout=FFPROBE_TIMEOUT)
        doc = json.loads(done.stdout.decode("utf-8", errors="replace") or "{}")
        start = float(next((st["start_time"] for st in doc.get("streams", []) if "start_time" in st), 0.0))
        packets = sorted((int(p["pos"]), float(p["pts_time"])) for p in doc.get("packets", [])
                         if "pos" in p and "pts_time" in p)
    except (OSError, subprocess.TimeoutExpired, ValueError, TypeError, KeyError, AttributeError):
        return [None] * len(chunks)
    if done.returncode != 0 or not packets:
        return [None] * len(chunks)
    positions = [p for p, _ in packets]
    out: list[float | None] = []
    at = 0
    for c in chunks:
        if not c:
            out.append(None)
            continue
        k = max(0, bisect.bisect_right(positions, at) - 1)    # the packet its first byte is in
        out.append(0.0 if at == 0 else max(0.0, packets[k][1] - start))
        at += len(c)
    return out


def audio_seconds(b64: object) -> float | None:
    """The length of a message's base64 audio chunk (MP3 or PCM as ElevenLabs sends), or None."""
    if not isinstance(b64, str) or not b64:
        return None
    try:
        import soundfile

        from animatronic.align.audio import quiet_decoder
        raw = base64.b64decode(b64, validate=False)
        with quiet_decoder():
            info = soundfile.info(io.BytesIO(raw))
        return info.frames / info.samplerate if info.samplerate else None
    except Exception:      # not decodable on its own (raw PCM, a damaged chunk): use the characters
        return None
