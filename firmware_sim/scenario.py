"""Scenario files: the servos on a simulated bus and what happens to them, in YAML.

```yaml
kind: dynamixel            # a servo family: dynamixel | maestro | ssc32 ... (optional; the CLI's argument wins)
protocol: 2                # optional: Dynamixel 1 or 2, Feetech sts or scs
baud: 1000000              # optional
faults: "seed=3,drop=0.02" # optional, the --faults grammar
servos:
  - {id: 1, model: XL330-M288-T, position: 2048, hard_stops: [1024, 3072]}
  - {id: 2, model: XL330-M288-T}
events:                    # seconds after the simulator starts
  - {at: 0.5, push: {id: 1, to: 1500, speed: 800}}      # by hand; felt only while torque is off
  - {at: 1.0, hard_stops: {id: 2, stops: [1800, 2300]}}
  - {at: 2.0, fault: unplug, id: 2}                      # unplug | replug | overload | overheat
  - {at: 3.0, fault: brownout}
```
Every mistake is a ConfigError naming the file, the entry and the key.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from dataclasses import dataclass, field

import animatronic.families as families
from animatronic.errors import ConfigError
from firmware_sim.servo import SimServoSpec

EVENT_FAULTS = ("unplug", "replug", "overload", "overheat", "brownout")
KINDS = families.names()


@dataclass
class Scenario:
    """A parsed scenario file: bus settings, the servos to build, and the timed events."""
    kind: str | None = None
    protocol: int | str | None = None
    baud: int | None = None
    faults: str | None = None
    servos: list[SimServoSpec] = field(default_factory=list)
    events: list["ScenarioEvent"] = field(default_factory=list)

    def timed_actions(self) -> list[tuple[float, Callable]]:
        """(at_s, action(sim)) pairs for `start_sim(events=...)`."""
        return [(e.at, e.apply) for e in self.events]

    def check_ids(self, ids: set[int], path: str) -> None:
        """Events must name servos that exist; checked once the servo list is final."""
        for i, e in enumerate(self.events):
            if e.servo is not None and e.servo not in ids:
                raise ConfigError(f"{path}: events[{i}]: no servo {e.servo} on the bus")


@dataclass(frozen=True)
class ScenarioEvent:
    """One timed event: a hand push, new hard stops, or a fault (see the module docstring)."""
    at: float
    kind: str                  # push | hard_stops | unplug | replug | overload | overheat | brownout
    servo: int | None
    args: tuple = ()

    def apply(self, sim) -> None:
        if self.kind == "push":
            sim.servo(self.servo).push_by_hand(*self.args)
        elif self.kind == "hard_stops":
            sim.servo(self.servo).set_hard_stops(self.args[0])
        else:
            sim.trigger(self.kind, self.servo)


def _int(where: str, key: str, value: object) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ConfigError(f"{where}: {key}: expected an integer, got {value!r}")
    return value


def _number(where: str, key: str, value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ConfigError(f"{where}: {key}: expected a finite number, got {value!r}")
    return float(value)


def _stops(where: str, value: object) -> tuple[int, int] | None:
    if value is None:
        return None
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise ConfigError(f"{where}: hard_stops: expected [lo, hi]")
    lo, hi = (_int(where, "hard_stops", v) for v in value)
    if lo > hi:
        raise ConfigError(f"{where}: hard_stops: lo {lo} is above hi {hi}")
    return lo, hi


def _list(path: str | os.PathLike[str], doc: dict, key: str) -> list:
    value = doc.get(key)
    if value is None:
        return []
    if not isinstance(value, list):
        raise ConfigError(f"{path}: {key}: expected a list of entries (- ...), got {value!r}")
    return value


def load_scenario(path: str | os.PathLike[str], default_model: str | None = None,
                  kind: str | None = None) -> Scenario:
    """Read a scenario file. A servo entry without `model:` gets `default_model`, or else the default
    of the bus kind (the file's `kind:`, else `kind`, else dynamixel; AX-12A under `protocol: 1`)."""
    import yaml

    try:
        with open(path, encoding="utf-8") as f:
            doc = yaml.safe_load(f)
    except OSError as e:
        raise ConfigError(f"{path}: {e.strerror}") from None
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        line = f":{mark.line + 1}" if mark is not None else ""
        raise ConfigError(f"{path}{line}: not valid YAML") from None
    if doc is None:
        doc = {}
    if not isinstance(doc, dict):
        raise ConfigError(f"{path}: a scenario is a mapping with servos: and events:")
    unknown = set(doc) - {"kind", "protocol", "baud", "faults", "servos", "events"}
    if unknown:
        raise ConfigError(f"{path}: unknown key '{sorted(unknown)[0]}'")
    if doc.get("kind") is not None and doc["kind"] not in KINDS:
        raise ConfigError(f"{path}: kind: expected one of {', '.join(KINDS)}, got {doc['kind']!r}")
    if doc.get("faults") is not None and not isinstance(doc["faults"], str):
        raise ConfigError(f"{path}: faults: expected a --faults string such as \"seed=3,drop=0.02\", "
                          f"got {doc['faults']!r}")
    sc = Scenario(kind=doc.get("kind"), faults=doc.get("faults"))
    if doc.get("protocol") is not None:
        value = doc["protocol"]
        # Dynamixel numbers its protocols (1, 2), Feetech names them (sts, scs).
        sc.protocol = value if value in ("sts", "scs") else _int(str(path), "protocol", value)
    if doc.get("baud") is not None:
        sc.baud = _int(str(path), "baud", doc["baud"])
    bus_kind = sc.kind or kind or "dynamixel"
    if default_model is None:
        # The family's default (Dynamixel under Protocol 1.0: the AX-12A).
        default_model = families.get(bus_kind).sim_model(sc.protocol)
    for i, entry in enumerate(_list(path, doc, "servos")):
        where = f"{path}: servos[{i}]"
        if not isinstance(entry, dict) or "id" not in entry:
            raise ConfigError(f"{where}: each servo needs at least an id")
        bad = set(entry) - {"id", "model", "position", "hard_stops"}
        if bad:
            raise ConfigError(f"{where}: unknown key '{sorted(bad)[0]}'")
        position = entry.get("position")
        sc.servos.append(SimServoSpec(
            id=_int(where, "id", entry["id"]), model=str(entry.get("model", default_model)),
            position=None if position is None else _int(where, "position", position),
            hard_stops=_stops(where, entry.get("hard_stops"))))
    for i, entry in enumerate(_list(path, doc, "events")):
        sc.events.append(_event(f"{path}: events[{i}]", entry))
    return sc


def _event(where: str, entry: object) -> ScenarioEvent:
    if not isinstance(entry, dict) or "at" not in entry:
        raise ConfigError(f"{where}: each event needs at: (seconds)")
    at = _number(where, "at", entry["at"])
    if at < 0:
        raise ConfigError(f"{where}: at: must be >= 0")
    if "push" in entry:
        push = entry["push"]
        if not isinstance(push, dict) or "id" not in push or "to" not in push:
            raise ConfigError(f"{where}: push: needs id: and to:")
        ident, to = _int(where, "push.id", push["id"]), _number(where, "push.to", push["to"])
        speed = _number(where, "push.speed", push.get("speed", 1000.0))
        if speed <= 0:
            raise ConfigError(f"{where}: push.speed: must be > 0")
        return ScenarioEvent(at, "push", ident, (to, speed))
    if "hard_stops" in entry:
        hs = entry["hard_stops"]
        if not isinstance(hs, dict) or "id" not in hs:
            raise ConfigError(f"{where}: hard_stops: needs id: and stops:")
        ident, stops = _int(where, "hard_stops.id", hs["id"]), _stops(where, hs.get("stops"))
        return ScenarioEvent(at, "hard_stops", ident, (stops,))
    if "fault" in entry:
        kind = entry["fault"]
        if kind not in EVENT_FAULTS:
            raise ConfigError(f"{where}: fault: '{kind}' is not one of {', '.join(EVENT_FAULTS)}")
        if kind == "brownout":
            return ScenarioEvent(at, "brownout", None)
        if "id" not in entry:
            raise ConfigError(f"{where}: fault {kind} needs id:")
        ident = _int(where, "id", entry["id"])
        return ScenarioEvent(at, kind, ident)
    raise ConfigError(f"{where}: expected one of push:, hard_stops:, fault:")
