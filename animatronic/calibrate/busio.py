"""Opening a robot's bus for the calibration tools, and the few reads they need beyond `Bus`.

Bus drivers live in `animatronic.bus`; the bus is opened through the command layer's
`open_robot_bus` (which starts the simulator for port "sim"). This module only adds what
`check` and `calibrate` need on top: a context manager, and the position limits the servos
themselves hold (Dynamixel's Min/Max Position Limit), read through the driver.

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


def read_position_limits(bus: Any, robot: Robot, ids: list[int]) -> dict[int, tuple[int, int]] | None:
    """The position limits the servos hold, per id (an id missing: unreadable); None where the bus
    has no such limits (`animatronic.bus.base.StreamingBus.read_position_limits`). `robot` is
    the file the bus was opened from (kept for the callers' signature)."""
    limits = bus.read_position_limits(ids)
    return None if limits is None else dict(limits)
