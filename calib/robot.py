"""The robot file (docs/cli.md, "Robot file"): dataclasses and the one validating loader, `load_robot`.

Every check a robot file gets happens here, once, so every command refuses a bad file the same way:
a `ConfigError` whose message names the file (and line), the servo and the key, e.g.

    robot.yaml:17: servo 'jaw': calibration: not strictly monotone at point 3 ([16.0, 2540])

Unknown keys are errors too, so a typo (`neutal:`) never passes silently.

What a bus kind accepts (its bauds, ids, models, the keys it adds to `bus:` and their checks)
and its defaults are its family's record (`animatronic.families.<kind>`); this loader applies them.

Defaults (documented for users in the shipped examples):
- `bus.port`: "sim"; `bus.baud`: the family's `default_baud` (dynamixel 57600, the X series'
  factory setting; maestro 115200; ssc32 9600, the SSC-32U's factory setting); the family's own
  `bus:` keys their defaults (`bus.protocol`, dynamixel only: 2).
- `rate_hz`: 100 (at most 1000); `lead_s`: 0.0; `on_exit`: hold.
- `neutral_speed` (device units/s, the gentle move to neutral at start, exit and on faults): the
  family's (dynamixel protocol 2: 400 ticks/s, ~35 deg/s; protocol 1, AX-12A: 120 units/s,
  ~35 deg/s; maestro: 2000 quarter-µs/s, ssc32: 500 µs/s, both ~45 deg/s on a 180 deg servo).
- a servo's `neutral`: the calibration curve's units at 0 mm (the rest pose), inside the limits.
- a servo's `dynamics` (speed, accel, lag_s, deadband; device units and seconds): every key the
  block leaves out, or the whole block, from the model's datasheet table (`calib.models.DYNAMICS`).
  `max_speed` stays a hard user limit on top of the servo's own speed.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import animatronic.families as families
from animatronic.errors import ConfigError
from calib import models
from calib.models import ServoDynamics, ServoModel
from calib.yamlio import line_of, node_line, read_yaml

#: The engine's six channels (docs/model.md), used when no parameter set's channels are given.
DEFAULT_CHANNELS: tuple[str, ...] = ("ULO", "LLO", "ULP", "LLP", "LW", "JO")

ON_EXIT = ("hold", "release")

#: Calibration points are millimetres of a face: anything beyond a metre is a typo, and points
#: closer than this spacing would make the curve's slope overflow (they cannot be measured anyway).
MAX_MM = 1000.0
MIN_MM_SPACING = 1e-6
#: Drive weights are ratios of millimetres; beyond this a weight is a typo (and could overflow the mix).
MAX_WEIGHT = 1000.0

_TOP_KEYS = {"name", "description", "bus", "rate_hz", "lead_s", "on_exit", "neutral_speed", "servos", "fapu"}
#: `bus:` keys: the common ones and every family's own (a key of another family gets its own message).
_BUS_KEYS = {"kind", "port", "baud"} | {k.name for f in families.all_families() for k in f.bus_keys}
_SERVO_KEYS = {"id", "model", "drive", "calibration", "limits", "neutral", "max_speed", "dynamics"}
#: Beyond these a dynamics value is a typo (units/s, units/s^2, s); the lag of a servo worth
#: streaming to is well under a second.
MAX_DYNAMICS = {"speed": 1e7, "accel": 1e9, "lag_s": 0.5}
#: Frames per second: a 1 Mbaud bus carries about a thousand sync writes to a head; beyond this a
#: rate is a typo (and would plan millions of frames per second of speech).
MAX_RATE_HZ = 1000.0


def default_neutral_speed(bus: "BusConfig") -> float:
    """Device units per second for the gentle move to neutral, when the file does not say."""
    return families.get(bus.kind).neutral_speed(bus)


@dataclass(frozen=True)
class BusConfig:
    """The `bus:` section of a robot file."""
    kind: str                 # a family's name (animatronic.families): dynamixel | maestro | ssc32 ...
    port: str                 # a device path or "sim"
    baud: int                 # bits/s (0 for a family with no line rate)
    protocol: int | None      # 1 or 2 for dynamixel; None for a family without the `protocol` key
    #: Where `port` came from, for error messages: the file's key, or the option the user typed.
    port_from: str = "bus.port"
    #: The family's own `bus:` keys (its record's `bus_keys`), validated, defaults filled in.
    options: dict[str, Any] = field(default_factory=dict, hash=False)


@dataclass(frozen=True)
class Servo:
    """One entry of `servos:`, validated; `spec` is what its model can reach."""
    name: str
    id: int                                   # Dynamixel ID, or the controller's channel number
    model: str
    drive: dict[str, float]                   # servo displacement (mm) = sum of weight * channel
    calibration: list[tuple[float, int]]      # (mm, device units), strictly monotone, file order
    limits: tuple[int, int]                   # (lo, hi) device units, lo < hi
    neutral: int
    max_speed: float | None
    spec: ServoModel = field(repr=False, compare=False)
    dynamics: ServoDynamics = field(repr=False)   # resolved: the file's values over the datasheet's

    @property
    def increasing(self) -> bool:
        """True when more mm means more device units (a reversed servo is a decreasing curve)."""
        (mm0, u0), (mm1, u1) = self.calibration[0], self.calibration[-1]
        return (u1 - u0) * (mm1 - mm0) > 0


@dataclass(frozen=True)
class Robot:
    """A whole validated robot file."""
    name: str
    bus: BusConfig
    rate_hz: float
    lead_s: float
    on_exit: str
    neutral_speed: float
    servos: dict[str, Servo]                  # in file order
    channels: tuple[str, ...]                 # the channel order a trajectory arrives in
    path: Path | None
    description: str = ""
    fapu: dict[str, float] | None = None      # the face's FAP units, mm (animatronic.fap.fapu)


class _Where:
    """Builds error messages that name the file, line, servo and key."""

    def __init__(self, path: str) -> None:
        self.path = path

    def error(self, msg: str, node: Any = None, key: Any = None, servo: str | None = None,
              what: str | None = None) -> ConfigError:
        line = None
        if node is not None:
            line = line_of(node, key) if key is not None else node_line(node)
        where = f"{self.path}:{line}" if line else self.path
        parts = [where]
        if servo is not None:
            parts.append(f"servo '{servo}'")
        if what is not None:
            parts.append(what)
        return ConfigError(": ".join(parts) + f": {msg}")


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _finite(v: Any) -> bool:
    return _is_number(v) and math.isfinite(v)


def _as_units(v: Any) -> int | None:
    """An integer device position (2048 or 2048.0), or None when `v` is not one."""
    if isinstance(v, bool) or not _finite(v) or float(v) != int(v):
        return None
    return int(v)


def _check_keys(w: _Where, node: Any, allowed: set[str], servo: str | None, what: str | None) -> None:
    for key in node:
        if key not in allowed:
            hint = ", ".join(sorted(allowed))
            raise w.error(f"unknown key '{key}' (expected one of: {hint})", node, key, servo, what)


def _load_bus(w: _Where, doc: Any) -> BusConfig:
    # A key that is missing has no line of its own: the message names the line of the mapping
    # that lacks it (`bus:`), or none for the file's top level (its first line is another key's).
    if "bus" not in doc:
        raise w.error("missing key 'bus'")
    bus = doc["bus"]
    if not isinstance(bus, dict):
        raise w.error("must be a mapping with kind, port, baud", doc, "bus", what="bus")
    _check_keys(w, bus, _BUS_KEYS, None, "bus")
    kinds = ", ".join(families.names())
    if "kind" not in bus:
        raise w.error(f"missing key 'kind' (one of: {kinds})", doc, "bus", what="bus")
    kind = bus["kind"]
    family = families.find(kind)
    if family is None:
        raise w.error(f"unknown bus kind {kind!r} (expected one of: {kinds})", bus, "kind", what="bus: kind")
    port = bus.get("port", "sim")
    if not isinstance(port, str) or not port:
        raise w.error(f"must be a device path or 'sim', not {port!r}", bus, "port", what="bus: port")
    if family.default_baud is None:
        if "baud" in bus:
            raise w.error(f"a {family.title} bus has no baud rate", bus, "baud", what="bus: baud")
        baud = 0
    else:
        baud = bus.get("baud", family.default_baud)
        if isinstance(baud, bool) or not isinstance(baud, int) or baud <= 0:
            raise w.error(f"must be a positive integer, not {baud!r}", bus, "baud", what="bus: baud")
        if family.bauds is not None and baud not in family.bauds:
            raise w.error(f"{baud} is not a {kind} baud rate (one of: {', '.join(map(str, family.bauds))})",
                          bus, "baud", what="bus: baud")
    options: dict[str, Any] = {}
    for key in family.bus_keys:
        try:
            options[key.name] = key.parse(bus.get(key.name, key.default))
        except ValueError as e:
            raise w.error(str(e), bus, key.name, what=f"bus: {key.name}") from None
    wrong = family.check_options(options) if family.check_options is not None else None
    if wrong is not None:
        key, message = wrong
        raise w.error(message, bus, key, what=f"bus: {key}")
    for other in sorted(_BUS_KEYS - {"kind", "port", "baud"} - set(options)):
        if other in bus:
            having = [(f, k) for f in families.all_families() for k in f.bus_keys if k.name == other]
            # One family with the key words the refusal its own way; several are named together.
            refused = (having[0][1].refused if len(having) == 1 else
                       f"only {' and '.join(f.title for f, _ in having)} buses have a {other}")
            raise w.error(refused, bus, other, what=f"bus: {other}")
    return BusConfig(kind=kind, port=port, baud=int(baud), protocol=options.get("protocol"), options=options)


def _positive(w: _Where, doc: Any, key: str, default: float, allow_zero: bool = False) -> float:
    v = doc.get(key, default)
    ok = _finite(v) and (v >= 0 if allow_zero else v > 0)
    if not ok:
        need = "a finite number >= 0" if allow_zero else "a positive finite number"
        raise w.error(f"must be {need}, not {v!r}", doc, key, what=key)
    return float(v)


def _load_drive(w: _Where, node: Any, name: str, channels: Sequence[str] | None) -> dict[str, float]:
    drive = node.get("drive")
    if not isinstance(drive, dict) or not drive:
        raise w.error("must map channels to weights, e.g. {JO: 1.0}", node, "drive", name, "drive")
    out: dict[str, float] = {}
    for ch, weight in drive.items():
        if channels is not None and ch not in channels:
            raise w.error(f"channel '{ch}' is not in the parameter set's channels ({', '.join(channels)})",
                          drive, ch, name, "drive")
        if not _finite(weight) or abs(weight) > MAX_WEIGHT:
            raise w.error(f"weight of '{ch}' must be a finite number within +-{MAX_WEIGHT:g}, not {weight!r}",
                          drive, ch, name, "drive")
        out[str(ch)] = float(weight)
    if all(v == 0.0 for v in out.values()):
        raise w.error("every weight is 0: the servo would never move", node, "drive", name, "drive")
    return out


def _load_calibration(w: _Where, node: Any, name: str, spec: ServoModel) -> list[tuple[float, int]]:
    cal = node.get("calibration")
    if not isinstance(cal, list) or len(cal) < 2:
        raise w.error("needs at least two [mm, units] points", node, "calibration", name, "calibration")
    points: list[tuple[float, int]] = []
    for i, item in enumerate(cal, start=1):
        units = _as_units(item[1]) if isinstance(item, list) and len(item) == 2 else None
        if units is None or not _finite(item[0]):
            raise w.error(f"point {i} must be [mm, integer units], not {item!r}", cal, i - 1, name, "calibration")
        if abs(item[0]) > MAX_MM:
            raise w.error(f"point {i}: {item[0]:g} mm is beyond +-{MAX_MM:g} mm", cal, i - 1, name, "calibration")
        if not spec.units_min <= units <= spec.units_max:
            raise w.error(f"point {i}: {units} is outside what a {spec.name} can reach "
                          f"({spec.units_min}..{spec.units_max} {spec.unit_name})", cal, i - 1, name, "calibration")
        points.append((float(item[0]), units))
    mm_sign = math.copysign(1.0, points[1][0] - points[0][0])
    u_sign = math.copysign(1.0, points[1][1] - points[0][1])
    for i in range(1, len(points)):
        dmm, du = points[i][0] - points[i - 1][0], points[i][1] - points[i - 1][1]
        if dmm * mm_sign <= 0 or du * u_sign <= 0:
            mm, u = points[i]
            raise w.error(f"not strictly monotone at point {i + 1} ([{mm:g}, {u}])", cal, i, name, "calibration")
        if abs(dmm) < MIN_MM_SPACING:
            raise w.error(f"points {i} and {i + 1} are closer than {MIN_MM_SPACING:g} mm", cal, i, name, "calibration")
    return points


def _load_servo(w: _Where, servos: Any, name: Any, bus: BusConfig,
                channels: Sequence[str] | None) -> Servo:
    node = servos[name]
    if not isinstance(name, str) or not name:
        raise w.error(f"servo names must be non-empty strings, not {name!r}", servos, name)
    if not isinstance(node, dict):
        raise w.error("must be a mapping with id, model, drive, calibration, limits", servos, name, name)
    _check_keys(w, node, _SERVO_KEYS, name, None)
    for key in ("id", "model", "drive", "calibration", "limits"):
        if key not in node:
            raise w.error(f"missing key '{key}'", servos, name, name)

    sid = node["id"]
    family = families.get(bus.kind)
    ids = family.ids
    if sid not in ids:
        raise w.error(f"must be a {ids.label} {ids.lo}..{ids.hi}, not {sid!r}", node, "id", name, "id")

    spec = models.lookup(bus.kind, str(node["model"]))
    if spec is None:
        raise w.error(f"unknown {bus.kind} servo model {node['model']!r} (known: "
                      f"{', '.join(models.models_for(bus.kind))})", node, "model", name, "model")
    if bus.protocol is not None and bus.protocol not in spec.protocols:
        raise w.error(f"a {spec.name} is driven with protocol {' or '.join(map(str, spec.protocols))}, "
                      f"but bus.protocol is {bus.protocol}", node, "model", name, "model")

    drive = _load_drive(w, node, name, channels)
    points = _load_calibration(w, node, name, spec)

    lim = node["limits"]
    lo = _as_units(lim[0]) if isinstance(lim, list) and len(lim) == 2 else None
    hi = _as_units(lim[1]) if lo is not None else None
    if lo is None or hi is None or lo >= hi:
        raise w.error(f"must be [lo, hi], integer device units with lo < hi, not {lim!r}",
                      node, "limits", name, "limits")
    if lo < spec.units_min or hi > spec.units_max:
        raise w.error(f"[{lo}, {hi}] is outside what a {spec.name} can reach "
                      f"({spec.units_min}..{spec.units_max} {spec.unit_name})", node, "limits", name, "limits")
    ceiling = family.units_ceiling(bus.options) if family.units_ceiling is not None else None
    if ceiling is not None and hi > ceiling:
        raise w.error(f"[{lo}, {hi}] goes beyond what this bus can command with its bus: settings "
                      f"(at most {math.floor(ceiling)} {spec.unit_name})", node, "limits", name, "limits")
    # Calibration points may lie beyond the limits (a curve measured over the whole travel, the
    # limits narrowed later to protect the mechanics): the curve maps, the limits clamp, last.

    if "neutral" in node:
        neutral = _as_units(node["neutral"])
        if neutral is None:
            raise w.error(f"must be integer device units, not {node['neutral']!r}", node, "neutral", name, "neutral")
        if not lo <= neutral <= hi:
            raise w.error(f"{neutral} is outside the limits [{lo}, {hi}]", node, "neutral", name, "neutral")
    else:
        neutral = _units_at_rest(points, lo, hi)

    max_speed = node.get("max_speed")
    if max_speed is not None and not (_finite(max_speed) and max_speed > 0):
        raise w.error(f"must be a positive number of device units per second, not {max_speed!r}",
                      node, "max_speed", name, "max_speed")
    dynamics = _load_dynamics(w, node, name, spec, hi - lo)
    return Servo(name=name, id=int(sid), model=spec.name, drive=drive, calibration=points, limits=(lo, hi),
                 neutral=neutral, max_speed=None if max_speed is None else float(max_speed), spec=spec,
                 dynamics=dynamics)


def _load_dynamics(w: _Where, node: Any, name: str, spec: ServoModel, span: int) -> ServoDynamics:
    """The servo's `dynamics:` block over its model's datasheet values; every key optional."""
    base = spec.dynamics
    block = node.get("dynamics")
    if block is None:
        if "dynamics" in node:
            raise w.error("is empty: give speed, accel, lag_s or deadband, or leave it out",
                          node, "dynamics", name, "dynamics")
        return base
    if not isinstance(block, dict):
        raise w.error(f"must be a mapping of {', '.join(ServoDynamics.KEYS)}, not {block!r}",
                      node, "dynamics", name, "dynamics")
    _check_keys(w, block, set(ServoDynamics.KEYS), name, "dynamics")
    values: dict[str, float] = {}
    for key in ServoDynamics.KEYS:
        if key not in block:
            values[key] = getattr(base, key)
            continue
        v = block[key]
        unit = spec.unit_name
        if key == "lag_s":
            ok, need = _finite(v) and 0 <= v <= MAX_DYNAMICS[key], f"seconds, 0..{MAX_DYNAMICS[key]:g}"
        elif key == "deadband":
            ok, need = _finite(v) and 0 <= v < span, f"{unit}, at least 0 and below the limits' span ({span})"
        else:
            per = f"{unit}/s" if key == "speed" else f"{unit}/s^2"
            ok, need = _finite(v) and 0 < v <= MAX_DYNAMICS[key], f"a positive number of {per} (at most {MAX_DYNAMICS[key]:g})"
        if not ok:
            raise w.error(f"{key}: must be {need}, not {v!r}", block, key, name, "dynamics")
        values[key] = float(v)
    return ServoDynamics(**values)


def _units_at_rest(points: list[tuple[float, int]], lo: int, hi: int) -> int:
    """The curve's units at 0 mm (clamped to its ends and the limits): the default neutral."""
    pts = sorted(points)
    xs, ys = [p[0] for p in pts], [p[1] for p in pts]
    if 0.0 <= xs[0]:
        u = float(ys[0])
    elif 0.0 >= xs[-1]:
        u = float(ys[-1])
    else:
        j = next(k for k in range(1, len(xs)) if xs[k] >= 0.0)
        f = (0.0 - xs[j - 1]) / (xs[j] - xs[j - 1])
        u = ys[j - 1] + f * (ys[j] - ys[j - 1])
    return int(min(max(round(u), lo), hi))


def load_robot(path: str | os.PathLike[str], channels: Sequence[str] | None = None) -> Robot:
    """Load and validate a robot file. `channels`: the parameter set's channels, in its order.

    Without `channels` the drive channels are not checked against a parameter set and
    `robot.channels` is docs/model.md's six (plus any other channel the file drives, in file order).
    """
    w = _Where(str(path))
    doc = read_yaml(path)
    if not isinstance(doc, dict):
        raise w.error("a robot file is a mapping with name, bus, servos (see config/robots/)")
    _check_keys(w, doc, _TOP_KEYS, None, None)
    name = doc.get("name", Path(path).stem)
    if not isinstance(name, str) or not name:
        raise w.error(f"must be a non-empty string, not {name!r}", doc, "name", what="name")
    description = doc.get("description", "")
    bus = _load_bus(w, doc)
    rate_hz = _positive(w, doc, "rate_hz", 100.0)
    if rate_hz > MAX_RATE_HZ:
        raise w.error(f"must be at most {MAX_RATE_HZ:g} frames per second, not {rate_hz:g}", doc, "rate_hz",
                      what="rate_hz")
    lead_s = _positive(w, doc, "lead_s", 0.0, allow_zero=True)
    on_exit = doc.get("on_exit", "hold")
    if on_exit not in ON_EXIT:
        raise w.error(f"must be one of {', '.join(ON_EXIT)}, not {on_exit!r}", doc, "on_exit", what="on_exit")
    neutral_speed = _positive(w, doc, "neutral_speed", default_neutral_speed(bus))

    servos_node = doc.get("servos")
    if not isinstance(servos_node, dict) or not servos_node:
        if "servos" not in doc:
            raise w.error("missing key 'servos'")
        raise w.error("needs at least one servo", doc, "servos", what="servos")
    servos: dict[str, Servo] = {}
    by_id: dict[int, str] = {}
    for sname in servos_node:
        servo = _load_servo(w, servos_node, sname, bus, channels)
        if servo.id in by_id:
            what = families.get(bus.kind).ids.word
            raise w.error(f"{what} {servo.id} is already used by servo '{by_id[servo.id]}'",
                          servos_node[sname], "id", sname, "id")
        by_id[servo.id] = sname
        servos[sname] = servo

    if channels is not None:
        chans = tuple(channels)
    else:
        extra = [c for s in servos.values() for c in s.drive if c not in DEFAULT_CHANNELS]
        chans = DEFAULT_CHANNELS + tuple(dict.fromkeys(extra))
    return Robot(name=name, bus=bus, rate_hz=rate_hz, lead_s=lead_s, on_exit=str(on_exit),
                 neutral_speed=neutral_speed, servos=servos, channels=chans,
                 path=Path(path), description=str(description or ""), fapu=_load_fapu(w, doc))


def _load_fapu(w: _Where, doc: Any) -> dict[str, float] | None:
    """The optional `fapu: {MNS0: mm, MW0: mm}`: this face's distances for FAP files."""
    if doc.get("fapu") is None:
        return None
    from animatronic.fap.fapu import FAPUValueError, fapu_from_mapping
    node = doc["fapu"]
    try:
        return fapu_from_mapping(dict(node) if isinstance(node, dict) else node)
    except FAPUValueError as e:
        if e.key is not None and isinstance(node, dict):
            raise w.error(str(e), node, e.key, what="fapu") from None
        raise w.error(str(e), doc, "fapu", what="fapu") from None
