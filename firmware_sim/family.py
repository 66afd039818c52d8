"""What a family's simulated device offers the simulator (`firmware_sim.simulator`).

A family record (`animatronic.families`) names its firmware as "module:Class"; the simulator
makes one instance per simulated bus and asks it the family-specific things: which servo models
and line rates the device accepts, where a servo may start, how the device is built on the
pseudo-terminal, and what a brownout does. The checks every family shares (ids in the record's
range, no id twice, hard stops in order, a start inside the model's reach) are the simulator's.
`ServoBusFirmware` is what the families of addressed servos with their own tables share.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from typing import Any

from firmware_sim.servo import SimContext, SimServo, SimServoSpec
from firmware_sim.wire import Wire


class SimFirmware(ABC):
    """One family's simulated device. `family`: its record (`animatronic.families.Family`)."""

    #: The servos report overload / overheating (the `overload=`, `overheat=` faults apply).
    hardware_errors: bool = False
    #: A start position of 0 means "pulses off" (hobby controllers), allowed whatever the reach.
    zero_is_off: bool = False

    def __init__(self, family: Any) -> None:
        self.family = family

    @abstractmethod
    def check(self, specs: Sequence[SimServoSpec], protocol: int | None, baud: int) -> int:
        """Refuse (ConfigError) models, protocols or line rates this device does not take;
        return the protocol version the bus speaks (0 for a bus that has none). Called after the
        shared checks of every spec."""

    @abstractmethod
    def reach(self, spec: SimServoSpec) -> tuple[int, int] | None:
        """Positions a servo of this spec can start at, device units (None: unknown model)."""

    @abstractmethod
    def build(self, ctx: SimContext, wire: Wire, specs: Sequence[SimServoSpec], baud: int,
              protocol: int) -> tuple[Any, dict[int, SimServo]]:
        """(the device fed the host's bytes, {id: simulated servo})."""

    @abstractmethod
    def brownout(self, device: Any, servos: dict[int, SimServo], ctx: SimContext, now: float) -> None:
        """Every servo (and the controller) resets: torque off, RAM back to defaults."""


class ServoBusFirmware(SimFirmware):
    """A bus of addressed servos that each keep their own table (Dynamixel, Feetech): the servos
    report hardware errors, and a brownout resets each servo still on the bus by itself (there
    is no controller in between)."""

    hardware_errors = True

    def brownout(self, device: Any, servos: dict[int, SimServo], ctx: SimContext, now: float) -> None:
        for s in servos.values():
            if not s.unplugged:
                s.reset()
        ctx.trace.record(now, -1, "brownout", 0)
