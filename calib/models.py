"""Servo model data: what each supported model can reach, in its bus's own units.

The tables are the servo families' (`animatronic.families`: each family's record holds its
models, with their reach, no-load speed, ping model number, and the calibration tool's jog steps
and margins, and their datasheet dynamics). This module indexes them by (bus kind, model name) for
the robot-file loader and the tools. Units are the device's own (docs/hardware.md): Dynamixel
position ticks, Maestro quarter-microseconds, SSC-32 microseconds; the same hobby model has a
range of 2000..10000 on a Maestro and 500..2500 on an SSC-32.

`ServoDynamics` is what the shaping stage plans with (speed and acceleration it can follow, response
lag, deadband): the datasheet defaults are in `DYNAMICS` below (each family's module says where
each number comes from); a robot file's `dynamics:` block overrides them per servo (`animatronic
calibrate` measures them where the servo reports its position). This table is the planner's only
source: the simulator (firmware_sim) keeps its own, independent physics, so that it tests the
planner rather than agreeing with it by construction.
"""

from __future__ import annotations

import animatronic.families as families
from animatronic.families.hobby import LOAD_DERATING
from animatronic.families.record import ServoDynamics, ServoModel

#: Every family's name: the `bus.kind`s a robot file may give.
BUS_KINDS: tuple[str, ...] = families.names()

#: What one device unit is, per bus kind (used in messages and tables).
UNIT_NAMES: dict[str, str] = {f.name: f.unit for f in families.all_families()}

MODELS: dict[tuple[str, str], ServoModel] = {(m.kind, m.name): m for f in families.all_families()
                                             for m in f.models}

DYNAMICS: dict[tuple[str, str], ServoDynamics] = {(f.name, name): d for f in families.all_families()
                                                  for name, d in f.dynamics.items()}


def models_for(kind: str) -> tuple[str, ...]:
    """The model names a bus kind accepts, in a stable order (for error messages)."""
    return tuple(name for (k, name) in MODELS if k == kind)


def lookup(kind: str, name: str) -> ServoModel | None:
    """The model `name` on a bus of `kind`, or None when that combination is not supported."""
    return MODELS.get((kind, name))


def by_model_number(number: int, kind: str = "dynamixel") -> str | None:
    """The model name a ping's model number stands for on a bus of `kind`."""
    family = families.find(kind)
    return None if family is None else family.by_model_number(number)


__all__ = ["BUS_KINDS", "DYNAMICS", "LOAD_DERATING", "MODELS", "UNIT_NAMES", "ServoDynamics", "ServoModel",
           "by_model_number", "lookup", "models_for"]
