"""Speech synthesis with timings: Festival (the default, `festival.py`) and espeak-ng (`espeak.py`).

Both return the phone segments of what they spoke on one timeline and write the audio (WAV)
atomically; `wav.py` holds the WAV helpers they share.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from animatronic.errors import ConfigError

#: The synthesisers `--tts` names, the default first.
ENGINES = ("festival", "espeak")

#: Speech rate factors each synthesiser speaks (1 = its normal rate): Festival's duration stretch
#: is accepted from 0.25 to 4; espeak-ng's words per minute run from 80 to 450 around its normal 175.
SPEED_RANGES: dict[str, tuple[float, float]] = {"festival": (0.25, 4.0), "espeak": (80 / 175, 450 / 175)}


def check_speed(speed: object, tts: str = "festival", name: str = "--speed") -> float:
    """`speed` as a float within `tts`'s range, or the one message every caller gives, naming
    `name` (the option, or the protocol's field)."""
    lo, hi = SPEED_RANGES[tts]
    if isinstance(speed, bool):
        raise ConfigError(f"{name}: {speed!r} is not a number")
    try:
        value = float(speed)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ConfigError(f"{name}: {speed!r} is not a number") from None
    if not math.isfinite(value) or not lo - 1e-9 <= value <= hi + 1e-9:
        raise ConfigError(f"{name}: {value:g} is outside {lo:.3g}..{hi:.3g} (the speech rate factors "
                          f"{tts} speaks; 1 is its normal rate)")
    return value


def check_tts(tts: str, name: str = "--tts") -> str:
    if tts not in ENGINES:
        raise ConfigError(f"{name}: {tts!r} is not one of {', '.join(ENGINES)}")
    return tts


def synthesizer(tts: str) -> Callable[..., list]:
    """The `synthesize` of TTS engine `tts` ("festival" or "espeak"), imported on demand."""
    if tts == "espeak":
        from animatronic.tts.espeak import synthesize
    else:
        from animatronic.tts.festival import synthesize
    return synthesize
