"""Bus drivers: the hardware interfaces. Each only moves values; none knows calibration or timing.

A driver is chosen by the robot file's `bus.kind`, like pyserial's URL handlers: `open_bus(...)`
imports `animatronic.bus.<kind>` and returns its `Bus`. See `animatronic.bus.base.Bus` for the
interface. This package imports nothing from the simulator: for port "sim" the command layer starts
it on a pseudo-terminal (`animatronic.simbus`) and the very same driver talks to it, so
`--port sim` exercises the real code path.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from animatronic.bus.base import StreamingBus
from animatronic.errors import BusError, ConfigError

KINDS = ("dynamixel", "maestro", "ssc32", "pca9685")


def _driver(kind: str, port: str, baud: int, protocol: int | None, names: dict[int, str],
            trace_path: str | None) -> StreamingBus:
    if kind == "dynamixel":
        from animatronic.bus.dynamixel import DynamixelBus
        return DynamixelBus(port, baud, protocol or 2, names, trace_path=trace_path)
    if kind == "maestro":
        from animatronic.bus.maestro import MaestroBus
        # Set Multiple Targets exists on the Mini Maestro (12/18/24 channels) only; a head that
        # uses a channel above 5 cannot be on a 6-channel Micro Maestro, so it is a Mini.
        multiple = any(ch > 5 for ch in names)
        return MaestroBus(port, baud, names, multiple_targets=multiple, trace_path=trace_path)
    if kind == "ssc32":
        from animatronic.bus.ssc32 import SSC32Bus
        return SSC32Bus(port, baud, names, trace_path=trace_path)
    raise ConfigError(f"bus.kind: unknown bus kind {kind!r} (one of {', '.join(KINDS)})")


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
    if bus_config.kind == "pca9685":
        # An I2C board: the transport is smbus2 on /dev/i2c-N (the simulator passes its own).
        from animatronic.bus.pca9685 import device_path, open_i2c, pca9685_bus
        path = device_path(port, bus_config.i2c.i2c_bus)
        return pca9685_bus(open_i2c(path), bus_config, names, path, trace_path)
    try:
        return _driver(bus_config.kind, port, bus_config.baud, bus_config.protocol, names, trace_path)
    except BusError as e:
        # The drivers name the robot file's key; the user may have typed the port as `--port`.
        origin = getattr(bus_config, "port_from", "bus.port")
        if origin != "bus.port" and str(e).startswith("bus.port:"):
            raise BusError(origin + str(e)[len("bus.port"):]) from None
        raise


def silence_hint(bus_config: Any) -> str:
    """Why no servo at all may answer: the line settings tried, and what else they could be."""
    line = f"{bus_config.baud} baud"
    if bus_config.kind == "pca9685":
        i2c = bus_config.i2c
        return (f"; nothing acknowledges address 0x{i2c.address:02X} on I2C bus {i2c.i2c_bus}: check "
                f"SDA, SCL, VCC and GND, the address jumpers (bus.address), and `i2cdetect -y {i2c.i2c_bus}`")
    if bus_config.kind == "dynamixel":
        tried = bus_config.protocol or 2
        return (f"; tried Dynamixel protocol {tried} at {line}: servos set to protocol {3 - tried} "
                f"(bus.protocol) or to a different baud (bus.baud) do not answer")
    return f"; tried {line}: a controller set to a different baud (bus.baud) does not answer"


__all__ = ["open_bus", "KINDS", "BusError"]
