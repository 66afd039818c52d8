"""The Dynamixel facts the driver uses: control-table addresses and error bits (the ROBOTIS
e-manual's, as docs/hardware.md "Protocol reference" lists them).

One `ControlTable` per protocol family (X series over Protocol 2.0, AX-12A over Protocol 1.0),
the Hardware Error Status / status-packet error bits, and their names for `error: ` lines.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass


@dataclass(frozen=True)
class ControlTable:
    """The addresses (and sizes) of the items the driver touches, per protocol family."""

    return_delay: int
    torque_enable: int
    goal_position: int
    goal_size: int
    present_position: int
    present_size: int
    speed: int                 # Profile Velocity (X) / Moving Speed (AX)
    speed_size: int
    units_per_speed_unit: float  # position ticks per second for one speed unit
    hardware_error: int | None   # Hardware Error Status (X); AX reports errors in every status
    bus_watchdog: int | None
    #: (Min Position Limit, Max Position Limit), 4 bytes each (X); None: the driver does not read
    #: them (the AX-12A's angle limits are another item, not checked against a robot file).
    position_limits: tuple[int, int] | None = None


# X-series (XL330, XL430, XM430 share these: e-manual, docs/hardware.md). 0.229 rpm x 4096 ticks / 60 s.
X_SERIES = ControlTable(9, 64, 116, 4, 132, 4, 112, 4, 0.229 * 4096 / 60, 70, 98, position_limits=(52, 48))
# AX-12A: 0.111 rpm per Moving Speed unit, 1024 ticks over 300 degrees (1228.8 per revolution).
AX_SERIES = ControlTable(5, 24, 30, 2, 36, 2, 32, 2, 0.111 * 1228.8 / 60, None, None)

HARDWARE_ERROR_BITS = {0: "input voltage error", 2: "overheating", 3: "motor encoder error",
                       4: "electrical shock", 5: "overload"}
# Protocol 1.0 status error byte: the hardware conditions that make streaming unsafe.
P1_ERROR_BITS = {0: "input voltage error", 2: "overheating", 5: "overload"}
ALERT_BIT = 0x80

#: Bus Watchdog (address 98) counts in units of 20 ms.
WATCHDOG_UNIT_S = 0.020


def describe_hardware_error(status: int, bits: Mapping[int, str] = HARDWARE_ERROR_BITS) -> str:
    names = [name for bit, name in sorted(bits.items()) if status & (1 << bit)]
    return ", ".join(names) or f"hardware error 0x{status:02X}"
