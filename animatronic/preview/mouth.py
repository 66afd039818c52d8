"""The mouth's shape from the six channels: the one geometry both the page and the video draw.

Coordinates are mm in the front view, x to the speaker's left-right, y up, origin at the point
where the lips touch at rest (docs/model.md: the channels are displacements from that rest pose).
Each outline is a list of path commands `(op, [x, y, ...])` with `op` in M, L, C, Z. The page's
JavaScript (assets/preview.js, `mouthPaths`) evaluates the same formulas from the same
`GEOMETRY` numbers; tests/test_preview_browser.py checks that both give the same outlines.
"""

from __future__ import annotations

from collections.abc import Mapping

Command = tuple[str, list[float]]
Outline = list[Command]

#: The rest face, in mm: an adult's mouth (about 50 mm corner to corner), lips just touching.
GEOMETRY: dict[str, float] = {
    "half_width": 25.0,        # corner to midline at rest
    "min_half_width": 12.0,    # rounding never draws a mouth narrower than this
    "upper_lip": 7.0,          # vermilion height of the upper lip at the cupid's-bow peaks
    "lower_lip": 9.0,          # vermilion height of the lower lip at the midline
    "min_lip": 3.0,            # retraction never thins a lip below this
    "protrusion_gain": 0.6,    # mm of visible lip height per mm of protrusion (a pout shows more lip)
    "bow_dip": 1.6,            # depth of the cupid's bow at the midline
    "upper_teeth_edge": -1.0,  # the upper incisors' edge: fixed to the skull, hidden at rest
    "teeth_half_width": 17.0,
    "lower_teeth_rest": -2.5,  # the lower incisors' edge at rest, behind the upper ones
    "lower_teeth_jaw": 0.55,   # the lower incisors sit about half-way from the jaw's hinge to the chin
    "chin": -40.0,             # bottom of the chin at rest; it drops by JO
    "jaw_half_width": 46.0,
    "view_left": -55.0, "view_right": 55.0, "view_top": 44.0, "view_bottom": -70.0,
    # the side view (x forward): the lips' most forward points at rest, and its own width
    "upper_lip_front": 4.0, "lower_lip_front": 3.5, "side_left": -17.0, "side_right": 17.0,
}

CHANNELS = ("ULO", "LLO", "ULP", "LLP", "LW", "JO")


def aperture(values: Mapping[str, float]) -> float:
    """Lip aperture ULO + LLO (mm), clamped at 0 for display (docs/model.md: <= 0 is closed)."""
    return max(0.0, float(values.get("ULO", 0.0)) + float(values.get("LLO", 0.0)))


def mouth_paths(values: Mapping[str, float], g: Mapping[str, float] = GEOMETRY) -> dict[str, Outline]:
    """Outlines of the face, lips, mouth opening and teeth for one frame of channel values (mm).

    Channels the parameter set lacks count as 0 (the rest pose).
    """
    v = {ch: float(values.get(ch, 0.0)) for ch in CHANNELS}
    w = max(g["min_half_width"], g["half_width"] + v["LW"] / 2.0)  # LW widens the whole mouth
    top, bottom = v["ULO"], -v["LLO"]
    if top < bottom:                # compression: the lips press together at their mean
        top = bottom = (top + bottom) / 2.0
    mid = (top + bottom) / 2.0      # the corners stay near the middle of the opening
    upper = max(g["min_lip"], g["upper_lip"] + g["protrusion_gain"] * v["ULP"])
    lower = max(g["min_lip"], g["lower_lip"] + g["protrusion_gain"] * v["LLP"])
    jaw = v["JO"]

    def inner(y: float, sign: float) -> list[Command]:
        """The inner edge of one lip, corner to corner (sign -1: left to right, +1: right to left)."""
        a, b = sign * w, -sign * w
        bend = mid + (y - mid) * 0.9
        return [("C", [a - sign * 0.3 * w, bend, sign * 0.45 * w, y, 0.0, y]),
                ("C", [-sign * 0.45 * w, y, b + sign * 0.3 * w, bend, b, mid])]

    opening: Outline = [("M", [-w, mid])] + inner(top, -1.0) + inner(bottom, 1.0) + [("Z", [])]
    peak, dip = top + upper, top + upper - g["bow_dip"]
    upper_lip: Outline = [
        ("M", [-w - 1.0, mid]),
        ("C", [-w + 0.2 * w, mid + upper * 0.8, -0.55 * w, peak, -0.28 * w, peak]),
        ("C", [-0.15 * w, peak, -0.06 * w, dip, 0.0, dip]),
        ("C", [0.06 * w, dip, 0.15 * w, peak, 0.28 * w, peak]),
        ("C", [0.55 * w, peak, w - 0.2 * w, mid + upper * 0.8, w + 1.0, mid]),
        ("L", [w, mid]),
    ] + inner(top, 1.0) + [("Z", [])]
    low = bottom - lower
    lower_lip: Outline = [
        ("M", [w + 1.0, mid]),
        ("C", [w - 0.15 * w, mid - lower * 0.9, 0.5 * w, low, 0.0, low]),
        ("C", [-0.5 * w, low, -w + 0.15 * w, mid - lower * 0.9, -w - 1.0, mid]),
        ("L", [-w, mid]),
    ] + inner(bottom, -1.0) + [("Z", [])]
    tw = g["teeth_half_width"]
    edge_up = g["upper_teeth_edge"]
    edge_low = g["lower_teeth_rest"] - g["lower_teeth_jaw"] * jaw
    upper_teeth = _rect(-tw, edge_up, tw, edge_up + 12.0)
    lower_teeth = _rect(-0.9 * tw, edge_low - 12.0, 0.9 * tw, edge_low)
    chin = g["chin"] - jaw
    jw = g["jaw_half_width"]
    face: Outline = [
        ("M", [-jw, g["view_top"] + 5.0]), ("L", [-jw, 8.0]),
        ("C", [-jw, -22.0 - 0.5 * jaw, -18.0, chin, 0.0, chin]),
        ("C", [18.0, chin, jw, -22.0 - 0.5 * jaw, jw, 8.0]),
        ("L", [jw, g["view_top"] + 5.0]), ("Z", []),
    ]
    return {"face": face, "opening": opening, "upper_teeth": upper_teeth, "lower_teeth": lower_teeth,
            "upper_lip": upper_lip, "lower_lip": lower_lip}


#: The nose base above the upper lip, and the nostrils (x, y, rx, ry): fixed to the skull.
NOSE: Outline = [("M", [-11.0, 26.0]), ("C", [-13.0, 30.0, -9.0, 36.0, -5.0, 40.0]), ("L", [5.0, 40.0]),
                 ("C", [9.0, 36.0, 13.0, 30.0, 11.0, 26.0]), ("C", [7.0, 22.5, -7.0, 22.5, -11.0, 26.0]),
                 ("Z", [])]
NOSTRILS = ((-5.0, 25.6, 2.6, 1.2), (5.0, 25.6, 2.6, 1.2))


def svg_d(outline: Outline) -> str:
    """An outline as an SVG path `d` (SVG's y points down)."""
    parts = []
    for op, xy in outline:
        coords = " ".join(f"{xy[i]:.3f} {-xy[i + 1]:.3f}" for i in range(0, len(xy), 2))
        parts.append(f"{op} {coords}".strip())
    return " ".join(parts)


def profile_paths(values: Mapping[str, float], g: Mapping[str, float] = GEOMETRY) -> dict[str, Outline]:
    """The side view beside the front one: the same lips in profile, x forward (mm), y as in front.

    Protrusion moves each lip's front by ULP / LLP; the jaw swings the chin down and back by JO.
    """
    v = {ch: float(values.get(ch, 0.0)) for ch in CHANNELS}
    top, bottom = v["ULO"], -v["LLO"]
    if top < bottom:
        top = bottom = (top + bottom) / 2.0
    upper = max(g["min_lip"], g["upper_lip"] + g["protrusion_gain"] * v["ULP"])
    lower = max(g["min_lip"], g["lower_lip"] + g["protrusion_gain"] * v["LLP"])
    fu, fl = g["upper_lip_front"] + v["ULP"], g["lower_lip_front"] + v["LLP"]
    jaw = v["JO"]
    chin_x, chin_y = 1.0 - 0.25 * jaw, g["chin"] - jaw
    sx, sy = 0.5 * v["LLP"] - 1.0 - 0.1 * jaw, bottom - lower - 4.0       # the groove under the lip
    back, edge = g["side_left"], g["view_top"] + 5.0
    face: Outline = [
        ("M", [back, edge]), ("L", [5.0, edge]), ("C", [7.0, 38.0, 14.0, 31.0, 14.5, 27.5]),
        ("C", [15.0, 24.5, 12.0, 23.0, 9.0, 22.8]), ("C", [6.0, 22.6, 3.5, 21.5, 2.5, 19.0]),
        ("L", [1.5, top + upper]), ("L", [0.0, (top + bottom) / 2.0]),
        ("L", [1.0 + 0.5 * v["LLP"], bottom - lower]),
        ("C", [sx + 0.5, bottom - lower - 1.5, sx, sy + 1.0, sx, sy]),
        ("C", [sx + 1.5, sy - 3.0, chin_x + 3.5, chin_y + 8.0, chin_x + 3.0, chin_y + 3.5]),
        ("C", [chin_x + 2.5, chin_y + 0.5, chin_x - 1.0, chin_y - 0.5, chin_x - 5.0, chin_y]),
        ("L", [back, chin_y + 4.0]), ("Z", []),
    ]
    # the gap between the lips, seen from the side: a wedge from their fronts into the mouth
    opening: Outline = [("M", [fu - 2.5, top]), ("L", [-1.0, top - 0.4 * (top - bottom)]),
                        ("L", [-1.0, bottom + 0.4 * (top - bottom)]), ("L", [fl - 2.5, bottom]), ("Z", [])]

    def lip(border: float, front: float, height: float, edge_y: float, sign: float) -> Outline:
        """One lip in profile, from the skin's border to its front and back along the contact."""
        return [("M", [border, edge_y + sign * height]),
                ("C", [front - 0.5, edge_y + sign * height, front, edge_y + sign * 0.6 * height,
                       front, edge_y + sign * 0.4 * height]),
                ("C", [front, edge_y + sign * 0.1 * height, front - 1.0, edge_y, front - 2.5, edge_y]),
                ("L", [-3.0, edge_y]), ("Z", [])]

    return {"side_face": face, "side_opening": opening,
            "side_upper_lip": lip(1.5, fu, upper, top, 1.0),
            "side_lower_lip": lip(1.0 + 0.5 * v["LLP"], fl, lower, bottom, -1.0)}


def _rect(x0: float, y0: float, x1: float, y1: float) -> Outline:
    return [("M", [x0, y0]), ("L", [x1, y0]), ("L", [x1, y1]), ("L", [x0, y1]), ("Z", [])]
