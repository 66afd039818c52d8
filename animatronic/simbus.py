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

import animatronic.families as families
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
    family = families.get(bus_config.kind)
    firmware = family.firmware_class()(family)
    if getattr(firmware, "in_process", False):
        return _open_in_process(firmware, family, bus_config, servos, specs, sim_faults, trace_path, rate_hz)
    try:
        sim = start_sim(kind=bus_config.kind, servos=specs, protocol=bus_config.protocol,
                        baud=bus_config.baud, faults=sim_faults or None, trace_path=trace_path,
                        stream_rate_hz=rate_hz)
    except ConfigError as e:
        raise _as_sim_faults_error(e) from None
    try:
        bus = open_bus(dataclasses.replace(bus_config, port=sim.port), servos)
    except BaseException:
        sim.stop()
        raise
    return _attach(bus, sim)


def _open_in_process(firmware: Any, family: Any, bus_config: Any, servos: Mapping[str, Any], specs: list,
                     sim_faults: str | None, trace_path: str | None, rate_hz: float) -> StreamingBus:
    """A family whose device has no serial line to stand behind (an I2C board) simulates it in
    this process: its firmware starts the simulated bus and the family's driver is made on the
    simulator's transport (`on_transport`) instead of the real one."""
    try:
        sim = firmware.start(specs, bus_config, faults=sim_faults or None, trace_path=trace_path,
                             stream_rate_hz=rate_hz)
    except ConfigError as e:
        raise _as_sim_faults_error(e) from None
    try:
        bus = family.driver_class().on_transport(sim.transport, bus_config,
                                                 {s.id: name for name, s in servos.items()}, "sim")
    except BaseException:
        sim.stop()
        raise
    return _attach(bus, sim)


def _as_sim_faults_error(e: ConfigError) -> ConfigError:
    """The simulator names its own option (`sim --faults`); here the user typed --sim-faults."""
    text = str(e)
    return ConfigError("--sim-faults:" + text[len("--faults:"):] if text.startswith("--faults:") else text)


def _attach(bus: StreamingBus, sim: Any) -> StreamingBus:
    """Tie the simulator to the bus: closing the bus stops it, and it hears when the voice starts."""
    bus.sim = sim
    bus.add_closer(sim.stop)
    bus.add_voice_listener(sim.mark_voice_start)
    return bus
