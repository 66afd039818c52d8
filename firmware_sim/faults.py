"""Faults on demand: the `--faults SPEC` grammar of docs/cli.md and the seeded dice that apply it.

SPEC is comma-separated `key=value` items: `seed=N`, `drop=P`, `corrupt=P`, `delay=MS`,
`late=P@MS`, `unplug=ID@T`, `overload=ID@T`, `overheat=ID@T` (several allowed), `brownout=T`
(several allowed). Times are seconds after the simulator started. Every random decision comes from
`random.Random(seed)` consulted once per reply packet, so the same spec, seed and traffic give the
same faults; `late` has dice of its own, so adding it leaves the drop and corrupt pattern as it was.
"""

from __future__ import annotations

import random
from dataclasses import dataclass, field

from animatronic.errors import ConfigError

TIMED_SERVO_FAULTS = ("unplug", "overload", "overheat")


@dataclass(frozen=True)
class TimedFault:
    """One fault that happens at a time: `unplug=2@3.5` is TimedFault(3.5, "unplug", 2)."""
    at_s: float
    kind: str              # unplug | overload | overheat | brownout
    servo: int | None      # None for brownout (every servo)


@dataclass
class FaultSpec:
    """A parsed `--faults SPEC`: the seed, the per-reply probabilities and delay, the timed faults."""
    seed: int = 0
    drop: float = 0.0
    corrupt: float = 0.0
    delay_ms: float = 0.0
    late: float = 0.0        # probability that a reply packet is held back `late_ms` more
    late_ms: float = 0.0
    timed: list[TimedFault] = field(default_factory=list)

    @property
    def empty(self) -> bool:
        return not (self.drop or self.corrupt or self.delay_ms or self.late or self.timed)


def _probability(key: str, text: str, option: str) -> float:
    try:
        p = float(text)
    except ValueError:
        raise ConfigError(f"{option}: {key}={text}: not a number") from None
    if not 0.0 <= p <= 1.0:
        raise ConfigError(f"{option}: {key}={text}: a probability must be between 0 and 1")
    return p


def _nonnegative(item: str, text: str, option: str, unit: str = "seconds") -> float:
    """A time (or delay) >= 0; `item` is the whole `key=value` for the message."""
    try:
        t = float(text)
    except ValueError:
        raise ConfigError(f"{option}: {item}: the time must be a number of {unit}") from None
    if not t >= 0.0 or t == float("inf"):
        raise ConfigError(f"{option}: {item}: the time must be >= 0 {unit}")
    return t


def parse_faults(spec: str | None, option: str = "--faults") -> FaultSpec:
    """Parse SPEC; ConfigError naming `option` and the bad item for anything malformed."""
    faults = FaultSpec()
    if spec is None or not spec.strip():
        return faults
    for raw in spec.split(","):
        item = raw.strip()
        if not item:
            continue
        key, sep, value = item.partition("=")
        key, value = key.strip().lower(), value.strip()
        if not sep or not value:
            raise ConfigError(f"{option}: '{item}': expected key=value")
        if key == "seed":
            try:
                faults.seed = int(value)
            except ValueError:
                raise ConfigError(f"{option}: seed={value}: the seed must be an integer") from None
        elif key in ("drop", "corrupt"):
            setattr(faults, key, _probability(key, value, option))
        elif key == "delay":
            faults.delay_ms = _nonnegative(item, value, option, unit="milliseconds")
        elif key == "late":
            p, at, ms = value.partition("@")
            if not at:
                raise ConfigError(f"{option}: late={value}: expected late=P@MS, e.g. late=0.05@40")
            faults.late = _probability(key, p, option)
            faults.late_ms = _nonnegative(item, ms, option, unit="milliseconds")
        elif key in TIMED_SERVO_FAULTS:
            ident, at, when = value.partition("@")
            if not at:
                raise ConfigError(f"{option}: {key}={value}: expected {key}=ID@SECONDS, e.g. {key}=3@2.5")
            try:
                servo = int(ident)
            except ValueError:
                raise ConfigError(f"{option}: {key}={value}: the servo id must be an integer") from None
            faults.timed.append(TimedFault(_nonnegative(item, when, option), key, servo))
        elif key == "brownout":
            faults.timed.append(TimedFault(_nonnegative(item, value, option), key, None))
        else:
            known = "seed, drop, corrupt, delay, late, unplug, overload, overheat, brownout"
            raise ConfigError(f"{option}: unknown fault '{key}' (known: {known})")
    faults.timed.sort(key=lambda f: f.at_s)
    return faults


class FaultDice:
    """Applies the probabilistic part of a FaultSpec to each reply packet, reproducibly."""

    def __init__(self, spec: FaultSpec) -> None:
        self.spec = spec
        self.rng = random.Random(spec.seed)
        self.late_rng = random.Random(f"late:{spec.seed}")
        self.dropped = 0
        self.corrupted = 0
        self.delayed = 0          # packets held back by `late`

    def apply(self, packet: bytes) -> tuple[bytes | None, float]:
        """The packet as it reaches the wire (None if lost) and its extra delay in seconds."""
        # Draw both numbers every time, so one setting does not shift the other's sequence.
        r_drop, r_corrupt = self.rng.random(), self.rng.random()
        index, mask = self.rng.randrange(max(1, len(packet))), self.rng.randrange(1, 256)
        r_late = self.late_rng.random()
        if r_drop < self.spec.drop:
            self.dropped += 1
            return None, 0.0
        if r_corrupt < self.spec.corrupt and packet:
            self.corrupted += 1
            damaged = bytearray(packet)
            damaged[index] ^= mask
            packet = bytes(damaged)
        delay_ms = self.spec.delay_ms
        if r_late < self.spec.late:
            self.delayed += 1
            delay_ms += self.spec.late_ms
        return packet, delay_ms / 1000.0
