"""Opening a robot's bus for the calibration tools, and the few reads they need beyond `Bus`.

Bus drivers live in `animatronic.bus`; the bus is opened through the command layer's
`open_robot_bus` (which starts the simulator for port "sim"). This module only adds what
`check` and `calibrate` need on top: a context manager, and the Dynamixel control-table position
limits (Min/Max Position Limit, addresses 52/48 on the X series), read where the driver can.

The bus it yields is a `WholeTransactions` view: a stop signal (Ctrl-C, SIGTERM, SIGHUP) that
arrives during a bus call is held until the call is over and raised then (an
interrupt inside a dynamixel-sdk transaction left the port "busy", and the way back to rest failed).
"""

from __future__ import annotations

import contextlib
import functools
from collections.abc import Iterator
from typing import Any

from animatronic.signals import deferred
from calib.robot import BusConfig, Robot

# X-series control table (docs/hardware.md): Max Position Limit 48, Min Position Limit 52, 4 bytes each.
_MAX_POSITION_LIMIT, _MIN_POSITION_LIMIT = 48, 52


#: The `Bus` calls that talk to the devices: each runs whole, whatever signal comes meanwhile.
TRANSACTIONS = frozenset({"ping", "write_goals", "read_positions", "set_torque", "set_speed", "close",
                          "read_position_limits", "recover"})


class WholeTransactions:
    """A bus whose transactions a stop signal never cuts in half: the signal is raised after the
    call (`animatronic.signals.deferred`). Everything else (`sim`, `has_feedback`...) passes through."""

    def __init__(self, bus: Any) -> None:
        self._bus = bus

    def __getattr__(self, name: str) -> Any:
        value = getattr(self._bus, name)
        if name not in TRANSACTIONS or not callable(value):
            return value

        @functools.wraps(value)
        def whole(*args: Any, **kwargs: Any) -> Any:
            with deferred():
                return value(*args, **kwargs)
        return whole


@contextlib.contextmanager
def open_robot_bus(robot: Robot, bus_cfg: BusConfig | None = None) -> Iterator[Any]:
    """The robot's bus (the simulator for port 'sim'), closed on exit whatever happens; its
    transactions run whole (`WholeTransactions`)."""
    from animatronic.simbus import open_robot_bus as open_bus
    with deferred():                          # a port half opened would never be closed
        bus = WholeTransactions(open_bus(bus_cfg or robot.bus, robot.servos))
    try:
        yield bus
    finally:
        bus.close()


#: Tries per control-table read: a reply lost on a busy bus must not pass for "nothing to compare".
READ_TRIES = 5


def read_position_limits(bus: object, robot: Robot, ids: list[int]) -> dict[int, tuple[int, int]] | None:
    """Control-table position limits per id on a protocol-2 Dynamixel bus (an id missing: unreadable);
    None where the bus has no such limits."""
    if robot.bus.kind != "dynamixel" or robot.bus.protocol != 2:
        return None
    reader = getattr(bus, "read_position_limits", None)
    if callable(reader):
        return dict(reader(ids))
    # The driver exposes its dynamixel-sdk handlers; read the two EEPROM items directly.
    ph, port = getattr(bus, "_ph", None), getattr(bus, "_port", None)
    if ph is None or port is None:
        return None
    out: dict[int, tuple[int, int]] = {}
    for i in ids:
        values = []
        for address in (_MIN_POSITION_LIMIT, _MAX_POSITION_LIMIT):
            for _ in range(READ_TRIES):
                with deferred():
                    value, result, _ = ph.read4ByteTxRx(port, i, address)
                if result == 0:
                    values.append(int(value))
                    break
        if len(values) == 2:
            out[i] = (values[0], values[1])
    return out
