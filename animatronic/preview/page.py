"""The self-contained preview page: faces, voice, controls and timeline in one HTML file.

Everything is inline (CSS, script, the channels as JSON, the WAV as a data URI), so the file opens
from disk with no network. The page exposes `window.seek(t)` (draws time t, returns what it drew),
`window.previewReady` and `window.mouthPaths(values)` for tests and users' scripts.
"""

from __future__ import annotations

import base64
import json
import math
from dataclasses import dataclass
from importlib import resources
from string import Template

import numpy as np

from animatronic.preview.mouth import CHANNELS, GEOMETRY, NOSE, NOSTRILS, svg_d
from animatronic.segments import Segment
from animatronic.trajectory import Trajectory

#: Screen pixels per mm of face: the page is at true scale, and says so.
SCALE_PX_PER_MM = 4.0
#: What each closure kind of a parameter file's `closures:` asks of the mouth (the legend).
CLOSURE_MEANS = {"bilabial": "the lips meet", "labiodental": "the lower lip meets the upper teeth"}


@dataclass(frozen=True)
class Face:
    """One face to draw: its caption and its motion (the six channels, mm, any time base)."""

    caption: str
    motion: Trajectory


@dataclass(frozen=True)
class Tracks:
    """All faces on one time base (the first face's), channel -> values, as both views draw them."""

    times: np.ndarray
    rate: float
    values: list[dict[str, np.ndarray]]

    def frame_at(self, t: float) -> int:
        """The frame shown at time t: the last one that started (the page's rule, to the epsilon:
        t * rate often lands a hair below an integer, 0.29 * 100 = 28.999...)."""
        k = math.floor((t - float(self.times[0])) * self.rate + 1e-6)
        return min(max(k, 0), len(self.times) - 1)

    def at(self, face: int, t: float) -> dict[str, float]:
        k = self.frame_at(t)
        return {ch: float(v[k]) for ch, v in self.values[face].items()}


def face_tracks(faces: list[Face]) -> Tracks:
    """Every face's six channels on the first face's frames, rounded to 0.01 mm (the page's size
    budget; the video draws the same numbers)."""
    times = faces[0].motion.times
    rate = faces[0].motion.rate if len(times) > 1 else 100.0
    values = []
    for f in faces:
        same = len(f.motion.times) == len(times) and np.allclose(f.motion.times, times)
        sampled = f.motion.values if same else f.motion.sample(times)
        values.append({ch: np.round(np.nan_to_num(sampled[:, f.motion.channels.index(ch)], nan=0.0), 2)
                       for ch in CHANNELS if ch in f.motion.channels})
    return Tracks(times, rate, values)


def _asset(name: str) -> str:
    return resources.files("animatronic.preview").joinpath("assets", name).read_text(encoding="utf-8")


def build_page(faces: list[Face], segments: list[Segment], closures: dict[str, str],
               wav: bytes | None, title: str, note: str = "", audio_seconds: float = 0.0) -> str:
    """The HTML text. Every face is sampled on the first one's time base, so one frame index
    shows the same instant in all of them; `closures` maps a segment label to its closure kind."""
    tracks = face_tracks(faces)
    times = tracks.times
    duration = page_duration(tracks, segments, audio_seconds)
    data = {
        "title": title,
        "scale": SCALE_PX_PER_MM,
        "geometry": GEOMETRY,
        "rate": tracks.rate,
        "t0": float(times[0]),
        "frames": len(times),
        "duration": round(duration, 6),
        "faces": [{"caption": f.caption, "values": {ch: v.tolist() for ch, v in values.items()}}
                  for f, values in zip(faces, tracks.values)],
        "segments": [{"label": s.label, "start": round(s.start, 6), "end": round(s.end, 6),
                      "closure": closures.get(s.label)} for s in segments],
    }
    # `</` inside the JSON would end the script element early.
    payload = json.dumps(data, separators=(",", ":"), ensure_ascii=False).replace("</", "<\\/")
    audio = ""
    if wav is not None:
        audio = ('<audio id="voice" preload="auto" src="data:audio/wav;base64,'
                 + base64.b64encode(wav).decode("ascii") + '"></audio>')
    by_kind: dict[str, set[str]] = {}
    for s in segments:
        if closures.get(s.label):
            by_kind.setdefault(closures[s.label], set()).add(s.label)
    kinds = [f'<b class="{_escape(kind)}">■</b> ' + _escape(f"{kind}, {CLOSURE_MEANS.get(kind, 'a closure')}: "
                                                          f"{' '.join(sorted(labels))}")
             for kind, labels in sorted(by_kind.items())]
    return Template(_asset("page.html")).substitute(
        title=_escape(title), note=_escape(note), scale=f"{SCALE_PX_PER_MM:g}",
        faces="\n".join(_face_svg(i, f.caption) for i, f in enumerate(faces)),
        duration=f"{duration:.6f}", view_width=_timeline_width(len(faces)),
        timeline_width=timeline_px(duration, _timeline_width(len(faces))),
        segments=_timeline(segments, closures, duration, timeline_px(duration, _timeline_width(len(faces)))), closures="; ".join(kinds) or "none in this utterance",
        audio=audio, data=payload, script=_asset("preview.js"))


def page_duration(tracks: Tracks, segments: list[Segment], audio_seconds: float = 0.0) -> float:
    """The utterance's length: the last frame, phone or audio sample, whichever ends later."""
    return max(float(tracks.times[-1]), max((s.end for s in segments), default=0.0), audio_seconds)


def _face_svg(index: int, caption: str) -> str:
    g = GEOMETRY
    x0, x1 = g["view_left"], g["view_right"]
    y0, y1 = -g["view_top"], -g["view_bottom"]     # SVG's y points down
    w, h = x1 - x0, y1 - y0
    return Template(_asset("face.svg")).substitute(
        index=index, caption=_escape(caption), width=f"{w * SCALE_PX_PER_MM:g}",
        height=f"{h * SCALE_PX_PER_MM:g}", viewbox=f"{x0:g} {y0:g} {w:g} {h:g}",
        nose=svg_d(NOSE), incisors=_incisors(), nostrils="".join(f'<ellipse class="nostril" cx="{x:g}" cy="{-y:g}" rx="{rx:g}" ry="{ry:g}"></ellipse>'
                                           for x, y, rx, ry in NOSTRILS),
        side_width=f"{(g['side_right'] - g['side_left']) * SCALE_PX_PER_MM:g}",
        side_viewbox=f"{g['side_left']:g} {y0:g} {g['side_right'] - g['side_left']:g} {h:g}",
        side_x0=f"{g['side_left']:g}", side_w=f"{g['side_right'] - g['side_left']:g}",
        side_label_x=f"{g['side_left'] + 2:g}",
        x0=f"{x0:g}", y0=f"{y0:g}", w=f"{w:g}", h=f"{h:g}",
        bar0=f"{x1 - 16:g}", bar1=f"{x1 - 6:g}", bary=f"{y1 - 6:g}", bartext=f"{y1 - 8:g}")


def _incisors() -> str:
    """The gaps between the upper teeth (fixed to the skull, so drawn once)."""
    edge = GEOMETRY["upper_teeth_edge"]
    xs = (0.0, -4.2, 4.2, -8.2, 8.2, -12.0, 12.0, -15.0, 15.0)
    return " ".join(f"M {x:g} {-edge:g} L {x:g} {-edge - 12:g}" for x in xs)


def _timeline_width(n_faces: int) -> int:
    g = GEOMETRY
    face_px = (g["view_right"] - g["view_left"] + g["side_right"] - g["side_left"]) * SCALE_PX_PER_MM + 1
    return max(900, int(math.ceil(n_faces * face_px + (n_faces - 1) * 16)))


#: The timeline's scale at the least: an utterance longer than the view fits scrolls (the page
#: keeps the cursor in sight) instead of squeezing 300 phones into 900 px, where labels overlap.
TIMELINE_PX_PER_S = 300.0
#: A label's width estimate at the timeline's 12 px font (DejaVu Sans, widest common glyphs), and
#: the margin kept inside its phone's box: a label that would not fit is left out (its box keeps
#: the tooltip), so no two labels ever overlap.
LABEL_CHAR_PX = 8.0
LABEL_MARGIN_PX = 2.0


def timeline_px(duration: float, view_px: int) -> int:
    """The timeline's width in px: the view's, or longer at TIMELINE_PX_PER_S for a long utterance."""
    return max(view_px, int(math.ceil(duration * TIMELINE_PX_PER_S)))


def label_fits(label: str, box_px: float) -> bool:
    return len(label) * LABEL_CHAR_PX + 2 * LABEL_MARGIN_PX <= box_px


def _timeline(segments: list[Segment], closures: dict[str, str], duration: float,
              width_px: float) -> str:
    """One rectangle per phone (closure phones filled: bilabial red, labiodental orange) with its
    label where it fits, in % of the width."""
    parts = []
    for s in segments:
        x, width = 100.0 * s.start / duration, 100.0 * (s.end - s.start) / duration
        kind = closures.get(s.label)
        cls = f" closure {kind}" if kind else ""
        tip = f"{s.label} {s.start:.3f}-{s.end:.3f} s" + (f" ({kind} closure)" if kind else "")
        parts.append(f'<rect class="seg{cls}" x="{x:.4f}%" y="4" width="{width:.4f}%" height="36">'
                     f'<title>{_escape(tip)}</title></rect>')
        if label_fits(s.label, width / 100.0 * width_px):
            parts.append(f'<text class="label{cls}" x="{x + width / 2:.4f}%" y="27">{_escape(s.label)}</text>')
    return "\n".join(parts)


def _escape(text: str) -> str:
    return (text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
            .replace('"', "&quot;"))
