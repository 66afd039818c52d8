"""Feetech firmware: the control tables as data (tables.py), one servo's rules (servo.py) and the
bus protocol of both families (bus.py: STS/SMS little-endian with SYNC_READ, SCS big-endian).

`check_specs` and `build` are what the simulator calls for `kind: feetech`.
"""

from __future__ import annotations

from collections.abc import Sequence

from animatronic.errors import ConfigError
from firmware_sim.feetech.tables import BAUD_CODES, MODELS, baud_code

PROTOCOLS = ("sts", "scs")
DEFAULT_MODEL = "STS3215"
DEFAULT_BAUD = 1_000_000
MAX_ID = 253


def check_specs(specs: Sequence, protocol: str | int | None, baud: int) -> str:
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


def build(ctx, specs: Sequence, baud: int, wire, protocol: str):
    """(the bus device, {id: servo}) for the simulator."""
    from firmware_sim.feetech.bus import FeetechBus
    from firmware_sim.feetech.servo import FeetechServo
    built = [FeetechServo(ctx, spec, baud) for spec in specs]
    return FeetechBus(built, wire, protocol), {s.spec.id: s for s in built}
