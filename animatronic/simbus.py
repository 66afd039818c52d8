"""Port "sim": start the simulated servo bus on a pseudo-terminal, then open it like any port.

The wiring of the applications (the commands, `calibrate`, the `Head`), beside the bus rather than
in it, so that the bus drivers (`animatronic.bus`) never import the simulator: `open_robot_bus` has
`animatronic.bus.open_bus`'s signature, and a `RobotSession` (or `check`, `calibrate`, a `Head`)
given it as its opener runs the same driver code against `firmware_sim` for "sim" and against the
real device for any other port.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

from animatronic.bus import open_bus
from animatronic.bus.base import StreamingBus
from animatronic.errors import ConfigError


def open_robot_bus(bus_config: Any, servos: Mapping[str, Any], sim_faults: str | None = None,
                   trace_path: str | None = None, *, rate_hz: float = 100.0,
                   sim_start: Mapping[int, int] | None = None) -> StreamingBus:
    """`open_bus`, and for port "sim" the simulator first: one simulated servo per entry of
    `servos`, at `sim_start[id]` (default: its neutral), with `sim_faults`; the trace is then the
    simulator's record of what it received. Closing the bus stops the simulator."""
    if str(bus_config.port) != "sim":
        return open_bus(bus_config, servos, sim_faults, trace_path, rate_hz=rate_hz)

    from firmware_sim import SimServoSpec, start_sim
    specs = [SimServoSpec(id=s.id, model=s.model,
                          position=int((sim_start or {}).get(s.id, s.neutral)), hard_stops=None)
             for s in servos.values()]
    if bus_config.kind == "pca9685":
        return _open_pca9685_sim(bus_config, servos, specs, sim_faults, trace_path, rate_hz)
    try:
        sim = start_sim(kind=bus_config.kind, servos=specs, protocol=bus_config.protocol or 2,
                        baud=bus_config.baud, faults=sim_faults or None, trace_path=trace_path,
                        stream_rate_hz=rate_hz)
    except ConfigError as e:
        # The simulator names its own option (`sim --faults`); here the user typed --sim-faults.
        text = str(e)
        raise ConfigError("--sim-faults:" + text[len("--faults:"):] if text.startswith("--faults:")
                          else text) from None
    try:
        bus = open_bus(dataclasses.replace(bus_config, port=sim.port), servos)
    except BaseException:
        sim.stop()
        raise
    bus.sim = sim
    bus.add_closer(sim.stop)
    bus.add_voice_listener(sim.mark_voice_start)
    return bus


def _open_pca9685_sim(bus_config: Any, servos: Mapping[str, Any], specs: list, sim_faults: str | None,
                      trace_path: str | None, rate_hz: float) -> StreamingBus:
    """An I2C board has no serial device to stand behind: the simulated PCA9685 runs in this
    process and the driver gets its SMBus-shaped transport instead of smbus2's."""
    from animatronic.bus.pca9685 import pca9685_bus
    from firmware_sim.pca9685_bus import start_pca9685_sim

    i2c = bus_config.i2c
    try:
        sim = start_pca9685_sim(specs, address=i2c.address, faults=sim_faults or None,
                                trace_path=trace_path, stream_rate_hz=rate_hz, i2c_hz=bus_config.baud)
    except ConfigError as e:
        text = str(e)
        raise ConfigError("--sim-faults:" + text[len("--faults:"):] if text.startswith("--faults:")
                          else text) from None
    try:
        bus = pca9685_bus(sim.transport, bus_config, {s.id: name for name, s in servos.items()}, "sim")
    except BaseException:
        sim.stop()
        raise
    bus.sim = sim
    bus.add_closer(sim.stop)
    bus.add_voice_listener(sim.mark_voice_start)
    return bus
