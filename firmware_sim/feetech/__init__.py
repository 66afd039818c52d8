"""Feetech firmware: the control tables as data (tables.py), one servo's rules (servo.py) and the
bus protocol of both families (bus.py: STS/SMS little-endian with SYNC_READ, SCS big-endian).

`FeetechFirmware` is what the simulator builds for `kind: feetech` (the family record names it).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from animatronic.errors import ConfigError
from firmware_sim.family import ServoBusFirmware
from firmware_sim.feetech.tables import BAUD_CODES, MODELS, baud_code
from firmware_sim.servo import SimContext, SimServo, SimServoSpec
from firmware_sim.wire import Wire

PROTOCOLS = ("sts", "scs")


class FeetechFirmware(ServoBusFirmware):
    """Feetech servos on one bus, STS/SMS (little-endian) or SCS (big-endian), as their models speak."""

    def check(self, specs: Sequence[SimServoSpec], protocol: str | int | None, baud: int) -> str:
        """The bus's protocol ("sts" or "scs") for these servos; ConfigError for anything wrong."""
        protocols = set()
        for spec in specs:
            if spec.model not in MODELS:
                raise ConfigError(f"servo id {spec.id}: unknown Feetech model '{spec.model}' "
                                  f"(known: {', '.join(MODELS)})")
            protocols.add(MODELS[spec.model].protocol)
        if baud_code(baud) is None:
            raise ConfigError(f"--baud {baud}: not a Feetech baud rate "
                              f"({', '.join(str(b) for b in BAUD_CODES.values())})")
        if protocol is not None and protocol not in PROTOCOLS:
            raise ConfigError(f"--protocol {protocol}: a Feetech bus speaks sts or scs")
        if len(protocols) > 1:
            raise ConfigError("the servos mix STS and SCS models on one bus (their byte orders differ)")
        found = protocols.pop()
        if protocol is not None and protocol != found:
            raise ConfigError(f"--protocol {protocol}: the models given speak {found}")
        return found

    def reach(self, spec: SimServoSpec) -> tuple[int, int] | None:
        info = MODELS.get(spec.model)
        return None if info is None else (0, info.position_max)

    def build(self, ctx: SimContext, wire: Wire, specs: Sequence[SimServoSpec], baud: int,
              protocol: str) -> tuple[Any, dict[int, SimServo]]:
        from firmware_sim.feetech.bus import FeetechBus
        from firmware_sim.feetech.servo import FeetechServo
        built = [FeetechServo(ctx, spec, baud) for spec in specs]
        servos: dict[int, SimServo] = {s.spec.id: s for s in built}
        return FeetechBus(built, wire, protocol), servos
