"""Bus drivers: the hardware interfaces. Each only moves values; none knows calibration or timing.

A driver is chosen by the robot file's `bus.kind`, like pyserial's URL handlers: `open_bus(...)`
imports the driver the kind's family record names (`animatronic.families.<kind>`: `driver`, by
import path, e.g. `animatronic.bus.dynamixel:DynamixelBus`) and opens it with its `from_config`.
See `animatronic.bus.base.Bus` for the interface. This package imports nothing from the simulator: for port "sim" the command layer starts
it on a pseudo-terminal (`animatronic.simbus`) and the very same driver talks to it, so
`--port sim` exercises the real code path.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import animatronic.families as families
from animatronic.bus.base import StreamingBus
from animatronic.errors import BusError, ConfigError

KINDS = families.names()


def _driver(kind: str, port: str, bus_config: Any, names: dict[int, str],
            trace_path: str | None) -> StreamingBus:
    family = families.find(kind)
    if family is None:
        raise ConfigError(f"bus.kind: unknown bus kind {kind!r} (one of {', '.join(KINDS)})")
    return family.driver_class().from_config(port, bus_config, names, trace_path)


def open_bus(bus_config: Any, servos: Mapping[str, Any], sim_faults: str | None = None,
             trace_path: str | None = None, *, rate_hz: float = 100.0,
             sim_start: Mapping[int, int] | None = None) -> StreamingBus:
    """Open the bus a robot file describes (`bus_config`: kind, port, baud, protocol).

    `servos`: name -> Servo (id, model). The driver records what it sent into `trace_path`.
    The port is a device path: the simulator behind "sim" is started by the command layer
    (`animatronic.simbus.open_robot_bus`), which then opens its pseudo-terminal here, so
    that this package depends on nothing but the serial port. `sim_faults`, `rate_hz` and
    `sim_start` exist for that opener's signature and mean nothing to a real port.
    """
    port = str(bus_config.port)
    if port == "sim":
        raise ConfigError("bus.port: 'sim' needs the simulator, which the command layer starts "
                          "(animatronic.simbus.open_robot_bus)")
    if sim_faults:
        raise ConfigError("--sim-faults: only with --port sim (real hardware makes its own faults)")
    names = {s.id: name for name, s in servos.items()}
    try:
        return _driver(bus_config.kind, port, bus_config, names, trace_path)
    except BusError as e:
        # The drivers name the robot file's key; the user may have typed the port as `--port`.
        origin = getattr(bus_config, "port_from", "bus.port")
        if origin != "bus.port" and str(e).startswith("bus.port:"):
            raise BusError(origin + str(e)[len("bus.port"):]) from None
        raise


def silence_hint(bus_config: Any) -> str:
    """Why no servo at all may answer: the line settings tried, and what else they could be."""
    return families.get(bus_config.kind).silence_hint(bus_config)


__all__ = ["open_bus", "KINDS", "BusError"]
