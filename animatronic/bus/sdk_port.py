"""What the vendor SDKs' serial ports (dynamixel-sdk, feetech-servo-sdk) need from this driver.

Both SDKs have the same `PortHandler` shape: they assume a 16 ms USB latency timer in their
receive timeout and poll their port in a tight loop. `SdkPort` is mixed in before each SDK's
`PortHandler` (`dynamixel_port`, `feetech`): it uses the port's real latency (sysfs; 4 ms for a
pseudo-terminal), yields while it waits, drops stale input before a request, and turns a port
that stops working (adapter unplugged) into a `BusFault` naming the bus. `SdkBus` is what a
driver over one of these ports does with it whatever the protocol: close it, collect the status
packets answering a sync read, and make it usable again after a transaction was cut short.
Packets are each protocol's own: the driver says how to receive one and what a status packet
holds; nothing here builds one or knows where its fields are.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Iterable
from typing import Any, TypeVar

from animatronic.bus.base import PORT_ERRORS, port_gone
from animatronic.bus.packet_bus import RETRIES, PacketBus

#: A status packet's reply, as a driver decodes it (a value, or bytes, with the error byte).
Reply = TypeVar("Reply")

#: Pause between polls of an empty receive buffer (about 1 byte time at 115200 baud).
POLL_S = 0.0001


def default_latency_ms(port: str, fallback_ms: float) -> float:
    """The USB-serial latency timer of `port` (sysfs), 4 ms for a pseudo-terminal, else
    `fallback_ms` (the SDK's own assumption, 16 ms in both).

    The SDKs' receive timeout is `bytes x byte_time + 2 x LATENCY_TIMER + 2` ms with a fixed 16 ms;
    with the real value a lost reply costs a few ms instead of 34 ms, so telemetry fits in a frame.
    A pseudo-terminal has no latency timer; 4 ms covers the in-process simulator thread's scheduling.
    """
    real = os.path.realpath(port)
    if real.startswith("/dev/pts/"):
        return 4.0
    sysfs = f"/sys/bus/usb-serial/devices/{os.path.basename(real)}/latency_timer"
    try:
        with open(sysfs) as f:
            return float(f.read().strip())
    except (OSError, ValueError):
        return float(fallback_ms)


class SdkPort:
    """Overrides of an SDK `PortHandler`'s port methods (`self.ser`, `self.port_name`,
    `self.tx_time_per_byte` are the SDK's): put it first, `class P(SdkPort, sdk.PortHandler)`."""

    latency_ms: float = 16.0

    # Every SDK transaction goes through these: a port that stops working mid-run (USB adapter
    # unplugged) becomes a BusFault naming the bus, never a raw OSError/termios.error.
    def readPort(self, length: int) -> bytes:  # noqa: N802 (SDK's name)
        # The SDK polls this in a tight loop while it waits for a reply. Yielding for a moment
        # when nothing has arrived keeps that wait from burning a core and, with the in-process
        # simulator, lets the simulator's thread take the GIL and answer in time.
        try:
            data = self.ser.read(length)
        except PORT_ERRORS as e:
            raise port_gone(self.port_name, e) from None
        if not data:
            time.sleep(POLL_S)
        return data

    def writePort(self, packet) -> int:  # noqa: N802 (SDK's name)
        # The SDKs hand over a list of byte values; pyserial turns it into these same bytes.
        try:
            return self.ser.write(bytes(packet))
        except PORT_ERRORS as e:
            raise port_gone(self.port_name, e) from None

    def clearPort(self) -> None:  # noqa: N802 (SDK's name)
        # feetech-servo-sdk only flushes output here; a late reply left in the input buffer would
        # then pass for the answer to the next request, so drop it (as dynamixel-sdk does).
        try:
            self.ser.reset_input_buffer()
        except PORT_ERRORS as e:
            raise port_gone(self.port_name, e) from None

    def setPacketTimeout(self, packet_length: int) -> None:  # noqa: N802 (SDK's name)
        self.packet_start_time = self.getCurrentTime()
        self.packet_timeout = self.tx_time_per_byte * packet_length + 2.0 * self.latency_ms + 2.0


class SdkBus(PacketBus):
    """A `PacketBus` driver over an SDK port (the Dynamixel and Feetech drivers). The subclass
    opens `_port` (an `SdkPort` PortHandler) and keeps in `_pending` / `_collected` a telemetry
    read in flight and its replies not yet checked."""

    _port: Any
    _open: bool
    _pending: Any
    _collected: Any
    #: The SDK's result codes for a good packet and for none before the timeout (each SDK has
    #: its own numbers).
    sdk_success: int
    sdk_rx_timeout: int

    def close(self) -> None:
        try:
            if self._open:
                self._open = False
                self._port.closePort()
                if self.trace:
                    self.trace.close()
        finally:
            self.run_closers()   # e.g. stop the simulator, whatever happened above

    def collect_status(self, ids: Iterable[int], receive: Callable[[], tuple[list[int], Any]],
                       reply: Callable[[list[int]], tuple[int, Reply] | None]) -> dict[int, Reply]:
        """The replies to the sync read just sent to `ids`: {id: reply}, whatever their order.

        Reads every status packet that arrives before the read's timeout (counted from the
        request): one silent servo must not hide the replies of the servos after it (both SDKs'
        GroupSyncRead stop at the first one missing). `receive` is the SDK's rxPacket on this
        port; `reply(packet)` is (id, the reply) for a status packet that answers this read, None
        for one that does not (a late reply to an earlier read of another item, told by its
        length). Bad packets count as corrupt, the servos that did not answer as missing."""
        got: dict[int, Reply] = {}
        wanted = set(ids)
        while wanted - got.keys():
            packet, result = receive()
            if result == self.sdk_rx_timeout:
                break
            if result != self.sdk_success:
                self.counters["corrupt_replies"] += 1
                if self._port.isPacketTimeout():
                    break
                continue
            answer = reply(packet)
            if answer is not None and answer[0] in wanted:
                got[answer[0]] = answer[1]
        self._port.is_using = False
        self.counters["missing_replies"] += len(wanted - got.keys())
        return got

    def read_positions(self, ids: Iterable[int]) -> dict[int, int | None]:
        """Present positions; a servo whose reply is lost is asked again, `RETRIES` reads in all."""
        ids = list(ids)
        out: dict[int, int | None] = {i: None for i in ids}
        for _ in range(RETRIES):
            missing = [i for i in ids if out[i] is None]
            if not missing:
                break
            out.update(self._read_present(missing))
        return out

    def _read_present(self, ids: list[int]) -> dict[int, int]:
        """One read of the present position of `ids`: {id: position} for those that replied."""
        raise NotImplementedError

    def recover(self) -> None:
        # An exception inside an SDK transaction leaves the port marked busy (every later
        # transaction would fail with COMM_PORT_BUSY) and maybe half a reply in the buffer.
        self._port.is_using = False
        self._pending = None
        self._collected = None
        try:
            self._port.clearPort()
        except Exception:
            pass
