"""The dynamixel-sdk port as this driver uses it: real receive timeouts, polite polling, port faults.

The overrides themselves are `sdk_port.SdkPort`'s, shared with the Feetech driver's port (both
SDKs' `PortHandler` have the same shape); this module binds them to dynamixel-sdk's.
"""

from __future__ import annotations

import dynamixel_sdk as sdk

from animatronic.bus import sdk_port
from animatronic.bus.sdk_port import POLL_S, SdkPort

__all__ = ["POLL_S", "PortHandler", "default_latency_ms"]


def default_latency_ms(port: str) -> float:
    """The USB-serial latency timer of `port` (sysfs), 4 ms for a pseudo-terminal, else
    dynamixel-sdk's 16 ms (see `sdk_port.default_latency_ms`)."""
    return sdk_port.default_latency_ms(port, sdk.port_handler.LATENCY_TIMER)


class PortHandler(SdkPort, sdk.PortHandler):
    """dynamixel-sdk's port with the receive timeout computed from this port's real latency."""
