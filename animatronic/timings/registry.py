"""Every timing format, in the order `--format` lists them and detection tries them.

A format is one module that declares its `FORMAT` (base.TimingFormat: name, extensions, how its
content is recognised, its reader); adding one is that module and one entry here.
"""

from __future__ import annotations

from animatronic.timings import csvfmt, htk, pho, polly, rhubarb, textgrid, xlabel
from animatronic.timings.base import TimingFormat

REGISTERED: tuple[TimingFormat, ...] = (
    xlabel.FORMAT,
    htk.FORMAT,       # also MOCHA/XRMB `START END LABEL` in seconds: htk.py picks the unit
    pho.FORMAT,
    textgrid.FORMAT,
    polly.FORMAT,
    csvfmt.FORMAT,
    rhubarb.FORMAT,
    htk.PHN,          # TIMIT .phn, by extension only (not a --format name)
)
BY_NAME: dict[str, TimingFormat] = {f.name: f for f in REGISTERED}
#: The `--format` choices: "auto" (detect), then every listed format.
FORMATS: tuple[str, ...] = ("auto",) + tuple(f.name for f in REGISTERED if f.listed)
