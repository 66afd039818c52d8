"""Dynamixel firmware: one servo's control table and rules (servo.py), what both protocols' device
sides share (packet_bus.py), and the bus protocols (protocol1.py for Protocol 1.0, protocol2.py for 2.0)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from animatronic.errors import ConfigError
from firmware_sim.control_tables import MODELS, baud_code
from firmware_sim.family import ServoBusFirmware
from firmware_sim.servo import SimContext, SimServo, SimServoSpec
from firmware_sim.wire import Wire


class DynamixelFirmware(ServoBusFirmware):
    """Dynamixel servos on one bus, Protocol 1.0 or 2.0 (as their models speak)."""

    def check(self, specs: Sequence[SimServoSpec], protocol: int | None, baud: int) -> int:
        protocols: set[int] = set()
        for spec in specs:
            if spec.model not in MODELS:
                raise ConfigError(f"servo id {spec.id}: unknown Dynamixel model '{spec.model}' "
                                  f"(known: {', '.join(MODELS)})")
            protocols.add(MODELS[spec.model].protocol)
            if baud_code(spec.model, baud) is None:
                rates = ", ".join(str(b) for b in MODELS[spec.model].baud_codes.values())
                raise ConfigError(f"--baud {baud}: {spec.model} cannot run at that rate ({rates})")
        if protocol is not None and protocol not in (1, 2):
            raise ConfigError(f"--protocol {protocol}: must be 1 or 2")
        if len(protocols) > 1:
            raise ConfigError("the servos mix Protocol 1.0 and 2.0 models on one bus")
        model_protocol = protocols.pop()
        if protocol is not None and protocol != model_protocol:
            raise ConfigError(f"--protocol {protocol}: the models given speak Protocol {model_protocol}.0")
        return model_protocol

    def reach(self, spec: SimServoSpec) -> tuple[int, int] | None:
        return (0, MODELS[spec.model].position_max) if spec.model in MODELS else None

    def build(self, ctx: SimContext, wire: Wire, specs: Sequence[SimServoSpec], baud: int,
              protocol: int) -> tuple[Any, dict[int, SimServo]]:
        from firmware_sim.dynamixel.protocol1 import Protocol1Bus
        from firmware_sim.dynamixel.protocol2 import Protocol2Bus
        from firmware_sim.dynamixel.servo import DynamixelServo
        built = [DynamixelServo(ctx, spec, baud) for spec in specs]
        servos: dict[int, SimServo] = {s.spec.id: s for s in built}
        return (Protocol2Bus if protocol == 2 else Protocol1Bus)(built, wire), servos
