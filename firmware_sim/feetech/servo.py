"""One Feetech servo's firmware: its control-table memory, the rules of reads and writes, its horn.

Memory is bytes as the servo stores them: 16-bit items little-endian on STS/SMS and big-endian on
SCS, signed items sign-magnitude (`|v|` with the item's sign bit set, never two's complement).
Rules (docs/hardware.md, "Feetech bus servos"):
- A Goal_Position is clamped to Min/Max_Position_Limit. Where Feetech's documents are silent the
  simulator chooses: any other value outside its item's range is clamped too (the status byte has
  no range-error bit to refuse it with), and a write that starts inside an item, or to a
  read-only or unknown address, changes nothing.
- EEPROM (addresses below 40) takes effect at once; it survives a power cycle only if Lock was 0
  (Feetech's "unlock, write, lock" for saving an ID).
- Torque_Enable 1 drives the horn to Goal_Position (which powers up as the present position);
  0 lets it go limp; 128 makes the present position read 2048 (Homing_Offset) and keeps torque.
- Goal_Velocity limits the speed (0: the motor's own), Acceleration the ramp (0: none).
- Hardware errors (voltage, angle sensor, overheat, current, overload) set the Status register and
  the ERR byte of every status packet; overheat, current and overload also cut the torque (the
  factory protection). Torque back on clears them.
Not simulated: multi-turn and step modes (Operating_Mode other than 0), Goal_Time, Phase bits
other than the speed unit, the potentiometer's dead zone of the SCS series.
"""

from __future__ import annotations

from firmware_sim.bus_servo import BusServo
from firmware_sim.feetech.tables import (BAUD_CODES, EEPROM_END, ERROR_BITS, MODELS, TABLES,
                                         UNLOADING, baud_code)
from firmware_sim.servo import SimContext, SimServoSpec

#: The servo is deaf for this long after power-up (boot), as after a brown-out.
BOOT_TIME_S = 0.05


def encode(value: int, size: int, big_endian: bool, sign: int | None) -> bytes:
    """`value` as the servo stores it: sign-magnitude on `sign`, in the bus's byte order."""
    raw = int(value)
    if sign is not None and raw < 0:
        raw = (-raw) | (1 << sign)
    raw &= (1 << (8 * size)) - 1
    return raw.to_bytes(size, "big" if big_endian else "little")


def decode(data: bytes, big_endian: bool, sign: int | None) -> int:
    raw = int.from_bytes(data, "big" if big_endian else "little")
    if sign is not None and raw & (1 << sign):
        return -(raw & ~(1 << sign))
    return raw


class FeetechServo(BusServo):
    """One STS/SMS or SCS servo on the bus."""

    units = "steps"

    def __init__(self, ctx: SimContext, spec: SimServoSpec, bus_baud: int) -> None:
        info = MODELS[spec.model]
        self.protocol = info.protocol
        super().__init__(ctx, spec, bus_baud, info, TABLES[self.protocol])
        self.deaf_until = 0.0
        self.registered: tuple[int, bytes] | None = None
        for name, it in self.items.items():
            self.set(name, it.default)
        self.mem[3], self.mem[4] = self.info.model_bytes
        self.set("ID", spec.id)
        code = baud_code(bus_baud)
        if code is not None:
            self.set("Baud_Rate", code)
        self.saved = bytes(self.mem[:EEPROM_END])    # what a power cycle restores
        self._ram_defaults()

    # -- memory ---------------------------------------------------------------------------------
    def get(self, name: str) -> int:
        it = self.items[name]
        return decode(bytes(self.mem[it.address:it.address + it.size]), self.info.big_endian, it.sign)

    def set(self, name: str, value: int) -> None:
        it = self.items[name]
        self.mem[it.address:it.address + it.size] = encode(value, it.size, self.info.big_endian, it.sign)

    def _ram_defaults(self) -> None:
        self.mem[:EEPROM_END] = self.saved
        for name, it in self.items.items():
            if it.address >= EEPROM_END:
                self.set(name, it.default)
        self.motion.drive(None)
        self.registered = None
        self._apply_profile()
        self.set("Goal_Position", self.reported_position())

    # -- plug state -----------------------------------------------------------------------------
    def listening(self, now: float) -> bool:
        """Powered, plugged, booted, and at the bus's baud rate."""
        if self.unplugged or now < self.deaf_until:
            return False
        return BAUD_CODES.get(self.get("Baud_Rate")) == self.bus_baud

    def heard(self, now: float) -> None:
        self.advance(now)

    def reset(self) -> None:
        now = self.ctx.now()
        self.advance(now)
        self._ram_defaults()
        self.deaf_until = now + BOOT_TIME_S

    # -- physics link ---------------------------------------------------------------------------
    def _offset(self) -> int:
        return self.get("Homing_Offset") if self.has("Homing_Offset") else 0

    def reported_position(self) -> int:
        return round(self.motion.position) - self._offset()

    def _goal(self) -> int | None:
        return self.get("Goal_Position")

    def _torque(self) -> bool:
        return bool(self.get("Torque_Enable"))

    def _apply_profile(self) -> None:
        v_motor = self._no_load_speed()
        speed = abs(self.get("Goal_Velocity"))
        self.motion.v_max = v_motor if speed == 0 else min(speed * self.info.speed_unit_ticks_s, v_motor)
        acc = self.get("Acceleration") if self.has("Acceleration") else 0
        self.motion.a_max = (self.info.max_accel_ticks_s2 if acc == 0
                             else min(acc * 100.0, self.info.max_accel_ticks_s2))

    def _refresh_live(self, now: float) -> None:
        self.advance(now)
        m = self.motion
        self.set("Present_Position", self.reported_position())
        self.set("Present_Velocity", round(m.velocity / self.info.speed_unit_ticks_s))
        self.set("Moving", int(m.moving))
        effort = self._effort()
        self.set("Present_Load", round(effort * 1000))
        self.set("Present_Current", round(abs(effort) * 150))

    # -- hardware errors ------------------------------------------------------------------------
    @property
    def error_bits(self) -> int:
        return self.get("Status")

    def raise_hardware_error(self, kind: str) -> None:
        if kind not in ERROR_BITS:
            raise ValueError(f"unknown hardware error {kind!r} (known: {', '.join(ERROR_BITS)})")
        with self.ctx.lock:
            now = self.ctx.now()
            self.advance(now)
            bit = ERROR_BITS[kind]
            if kind == "overheat":
                self.set("Present_Temperature", self.get("Max_Temperature_Limit") + 1)
            if kind == "voltage":
                self.set("Present_Voltage", self.get("Min_Voltage_Limit") - 1)
            self.set("Status", self.get("Status") | bit)
            if kind in UNLOADING:
                self.set("Torque_Enable", 0)
                self.motion.drive(None)
            self.ctx.trace.record(now, self.spec.id, kind, bit)

    # -- the firmware's read / write rules ------------------------------------------------------
    def read(self, address: int, length: int, now: float) -> bytes | None:
        """The bytes at `address`, or None for a read past the table."""
        if length == 0 or address + length > self.table_end:
            return None
        self._refresh_live(now)
        return bytes(self.mem[address:address + length])

    def check_write(self, address: int, data: bytes) -> list[tuple[str, int]] | None:
        """The (item, value) pairs a write stores, clamped to each item's range; None if refused."""
        changes: list[tuple[str, int]] = []
        a, end = address, address + len(data)
        if not data:
            return None
        while a < end:
            entry = self.by_address.get(a)
            if entry is None:
                return None
            name, it = entry
            if a + it.size > end or it.access != "RW":
                return None
            value = decode(bytes(data[a - address:a - address + it.size]), self.info.big_endian, it.sign)
            lo, hi = it.lo, it.hi
            if name == "Goal_Position":
                lo, hi = self.get("Min_Position_Limit"), self.get("Max_Position_Limit")
            if name == "Torque_Enable":
                value = value if value in (0, 1) or (value == 128 and self.has("Homing_Offset")) else 1
            elif lo is not None and hi is not None:
                value = min(max(value, lo), hi)
            changes.append((name, value))
            a += it.size
        return changes

    def apply_write(self, changes: list[tuple[str, int]], now: float) -> None:
        self.advance(now)
        for name, value in changes:
            if name == "Torque_Enable" and value == 128:
                # Calibrate the middle: the present position is called 2048 from now on.
                self.set("Homing_Offset", round(self.motion.position) - 2048)
                self.set("Goal_Position", 2048)       # hold where it is, in the new frame
                value = 1
            self.set(name, value)
            self.ctx.trace.record(now, self.spec.id, _trace_name(name), value)
            if name == "Torque_Enable":
                if value:
                    self.set("Status", 0)
                    self.motion.drive(self.get("Goal_Position") + self._offset())
                else:
                    self.motion.drive(None)
            elif name == "Goal_Position" and self._torque():
                self.motion.drive(value + self._offset())
        if self.get("Lock") == 0:
            self.saved = bytes(self.mem[:EEPROM_END])
        if any(name in ("Goal_Velocity", "Acceleration") for name, _ in changes):
            self._apply_profile()


#: Trace command names: the words the other firmwares use for the same things.
_TRACE = {"Goal_Position": "goal", "Torque_Enable": "torque", "Goal_Velocity": "velocity",
          "Acceleration": "acceleration", "Return_Delay_Time": "return_delay_time", "Lock": "lock"}


def _trace_name(name: str) -> str:
    return _TRACE.get(name, name.lower())
