"""The types of a family record (`Family`) and of what it holds: the schema is in the package docstring.

Plain data and small functions only: every stage reads these, so this module imports none of them.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any


@dataclass(frozen=True)
class ServoModel:
    """One servo model on one family's bus."""

    name: str
    kind: str                      # the family's name (dynamixel | maestro | ssc32 ...)
    protocols: tuple[int, ...]     # protocol versions the project drives it with; () where the bus has none
    model_number: int              # what a ping reports (0: the device has none)
    units_min: int                 # lowest position the model can be commanded to
    units_max: int                 # highest
    no_load_speed: float           # device units per second
    jog_fine: int                  # calibrate: small arrow-key step, device units
    jog_coarse: int                # calibrate: large arrow-key step
    margin: int                    # calibrate: least safety margin inside a recorded range
    has_feedback: bool             # the servo reports its position (so it can be moved by hand)

    @property
    def unit_name(self) -> str:
        from animatronic.families import get
        return get(self.kind).unit

    @property
    def dynamics(self) -> "ServoDynamics":
        """The datasheet dynamics of this model (what a robot file's `dynamics:` overrides)."""
        from animatronic.families import get
        return get(self.kind).dynamics[self.name]


@dataclass(frozen=True)
class ServoDynamics:
    """How a servo follows its goal, in its bus's device units (robot file `dynamics:`)."""

    speed: float      # device units/s it can move under load
    accel: float      # device units/s^2
    lag_s: float      # s from a goal being sent to the servo following it
    deadband: float   # device units: a smaller goal change does not move it

    KEYS = ("speed", "accel", "lag_s", "deadband")


@dataclass(frozen=True)
class IdRange:
    """The ids (or channel numbers) a family's bus addresses, and what messages call one."""

    lo: int            # lowest id
    hi: int            # highest id
    label: str         # robot file messages: "must be a <label> 0..hi" ("Dynamixel ID", "channel number")
    word: str          # "<word> 3 is already used by ..." ("ID", "channel")
    sim_word: str      # the simulator's messages ("servo id", "channel")

    def __contains__(self, value: object) -> bool:
        return (isinstance(value, int) and not isinstance(value, bool)
                and self.lo <= value <= self.hi)


@dataclass(frozen=True)
class BusKey:
    """A key the family adds to the robot file's `bus:` section (e.g. Dynamixel's `protocol`).

    `parse(value)` returns the validated value or raises `ValueError` whose text completes
    "bus: <key>: ..." (the loader adds the file, line and key). `refused` is the message when the
    key is given on a bus of a family that does not have it."""

    name: str
    default: Any
    parse: Callable[[Any], Any]
    refused: str


@dataclass(frozen=True)
class Family:
    """One servo family: everything the stages need to know about a kind of bus (see the package
    docstring for the meaning and units of every field)."""

    name: str
    title: str
    unit: str
    driver: str
    firmware: str
    ids: IdRange
    default_baud: int | None
    bauds: tuple[int, ...] | None
    bus_keys: tuple[BusKey, ...]
    neutral_speed: Callable[[Any], float]
    silence_hint: Callable[[Any], str]
    hold_frames: float
    pulse_wait_s: float
    models: tuple[ServoModel, ...]
    dynamics: Mapping[str, ServoDynamics]
    sim_baud: int
    sim_model: Callable[[int | None], str]
    sim_id: int = 0
    doc: str = field(default="", compare=False)
    #: The bus keys checked together, once each is valid on its own: the first wrong one as
    #: (key, message), or None. None: the keys are independent.
    check_options: Callable[[Mapping[str, Any]], tuple[str, str] | None] | None = None
    #: The largest value, in the family's unit, the bus can command with these options (a PWM
    #: board's pulse must end inside its period), or None: the models' own range is the bound.
    units_ceiling: Callable[[Mapping[str, Any]], float | None] | None = None

    def model(self, name: str) -> ServoModel | None:
        """The model `name` of this family, or None."""
        return next((m for m in self.models if m.name == name), None)

    def by_model_number(self, number: int) -> str | None:
        """The model name a ping's model number stands for (None: unknown, or the bus has none)."""
        return next((m.name for m in self.models if m.model_number and m.model_number == number), None)

    def bus_key(self, name: str) -> BusKey | None:
        return next((k for k in self.bus_keys if k.name == name), None)

    def driver_class(self) -> Any:
        """The driver (a `animatronic.bus.base.StreamingBus` subclass), imported now."""
        return resolve(self.driver)

    def firmware_class(self) -> Any:
        """The simulator's firmware (a `firmware_sim.family.SimFirmware` subclass), imported now."""
        return resolve(self.firmware)


def resolve(path: str) -> Any:
    """"package.module:Name" -> the object, importing the module (lazily: a family record names
    its driver and firmware by path, so that reading the record imports no later stage)."""
    module, _, name = path.partition(":")
    if not module or not name:
        raise ValueError(f"{path!r}: expected 'package.module:Name'")
    return getattr(importlib.import_module(module), name)
