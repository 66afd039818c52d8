"""Servo families: one record per kind of bus, read by every stage that needs to know one.

A robot file's `bus.kind` names a family. Everything the project knows about that kind of bus
lives in its record, `FAMILY` in `animatronic/families/<name>.py`: the robot file's loader
(`calib.robot`), the model tables (`calib.models`), the planner's controller model
(`animatronic.shaping.plant`), the drivers' opener (`animatronic.bus.open_bus`), the simulator
(`firmware_sim`, `animatronic.simbus`, `animatronic sim`) and `calibrate` all read it. This package
sits at the base of the stage order and imports no stage: the record names its driver and its
simulator firmware by import path ("package.module:Name"), imported only when used.

Adding a family is three new modules: its record here, its driver in `animatronic/bus/`, its
firmware in `firmware_sim/`. The registry finds the record by its module (`names()` lists every
module of this package that defines `FAMILY`), and tests/test_families.py checks it is complete.

The record (`Family`), field by field:

- `name` (str): the `bus.kind` of a robot file; also the module's name.
- `title` (str): how messages name the family ("Dynamixel").
- `unit` (str): what one device unit of position is ("ticks", "quarter-µs", "µs"). Every
  position, speed (units/s), acceleration (units/s²) and deadband of this family is in it.
- `driver` (str): "module:Class" of the bus driver, an `animatronic.bus.base.StreamingBus`
  with a classmethod `from_config(port, bus_config, names, trace_path)` that opens it.
- `firmware` (str): "module:Class" of the simulated device, a `firmware_sim.family.SimFirmware`
  (checks the simulated servos, builds the device on the pty, says what faults it can raise).
- `ids` (`IdRange`): the ids or channel numbers the bus addresses (`lo`..`hi`, inclusive) and
  the words messages use for one (`label` in the robot file's, `word` for duplicates,
  `sim_word` in the simulator's).
- `default_baud` (int | None): `bus.baud` when the robot file gives none (bits/s); None for a
  bus with no line rate (then `bus.baud` is refused).
- `bauds` (tuple of int | None): the rates `bus.baud` may take; None: any positive integer.
- `bus_keys` (tuple of `BusKey`): the keys the family adds to the robot file's `bus:` section,
  each with its default, its validation (`parse(value)` returns the value or raises
  `ValueError`) and the message when a bus of another family is given it. Validated values are
  in `BusConfig.options`; `protocol` also in `BusConfig.protocol`.
- `neutral_speed` (bus config -> float): the default `neutral_speed`, device units/s: the
  gentle move to neutral at start, exit and on faults.
- `silence_hint` (bus config -> str): appended to "no servo answers": the line settings tried,
  and what else they could be.
- `hold_frames` (float): what the controller does with a frame, in frames of delay against the
  straight line through the goals: 0.5 for a goal held until the next frame, 1.0 for a ramp
  over one frame period.
- `pulse_wait_s` (float, s): on average how long a new goal waits for the controller's next
  pulse (0 where the goal is taken at once).
- `models` (tuple of `ServoModel`): the servo models the family's bus accepts, each with its
  reach (device units), no-load speed (units/s), ping model number, protocols, feedback, and
  the calibration tool's jog steps and safety margin (device units).
- `dynamics` ({model name: `ServoDynamics`}): the datasheet dynamics the planner uses where a
  robot file's `dynamics:` block does not say (speed units/s, accel units/s², lag_s s,
  deadband units). The simulator keeps its own physics, so that it tests the planner rather
  than agreeing with it by construction.
- `sim_baud` (int, bits/s): the simulator's default line rate, for its byte timing.
- `sim_model` (protocol | None -> str): the model of a simulated servo that names none.
- `sim_id` (int, default 0): the id of the one servo a simulator started without a list has.
- `doc` (str): a paragraph on the family (its module's docstring).
- `check_options` (options -> (key, message) | None, optional): the bus keys checked together once
  each is valid alone (a PCA9685's `pwm_hz` must be one its oscillator can give).
- `units_ceiling` (options -> float | None, optional): the largest value the bus can command with
  these options, below the models' own (a PCA9685's pulse must end inside its PWM period).
"""

from __future__ import annotations

import functools
import importlib
import pkgutil

from animatronic.families.record import BusKey, Family, IdRange, ServoDynamics, ServoModel, resolve


@functools.cache
def _registry() -> dict[str, Family]:
    found: dict[str, Family] = {}
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda i: i.name):
        module = importlib.import_module(f"{__name__}.{info.name}")
        family = getattr(module, "FAMILY", None)
        if isinstance(family, Family):
            if family.name != info.name:
                raise RuntimeError(f"{module.__name__}: FAMILY.name is {family.name!r}, "
                                   f"not the module's name")
            found[family.name] = family
    return found


def names() -> tuple[str, ...]:
    """Every family's name, sorted (the `bus.kind`s a robot file may give)."""
    return tuple(_registry())


def get(kind: str) -> Family:
    """The record of `kind`; KeyError for a kind no family has (callers word the error)."""
    return _registry()[kind]


def find(kind: object) -> Family | None:
    """The record of `kind`, or None (for validating user input)."""
    return _registry().get(kind) if isinstance(kind, str) else None


def all_families() -> tuple[Family, ...]:
    return tuple(_registry().values())


__all__ = ["BusKey", "Family", "IdRange", "ServoDynamics", "ServoModel", "all_families", "find", "get",
           "names", "resolve"]
