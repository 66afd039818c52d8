"""One simulated Dynamixel: its control-table memory, the firmware rules for reading and writing it,
and the link between the table and the motion model.

Firmware rules implemented (ROBOTIS e-manual; docs/hardware.md): writes must cover whole items (data
length error otherwise), read-only and undefined addresses refuse writes (access error), the
EEPROM area is locked while Torque Enable is 1 on the X series (access error), values outside an
item's range are refused (data range error; Goal Position against the position limits), a write is
all-or-nothing. Hardware errors latch in Hardware Error Status, set the alert bit on every status
and cut torque where Shutdown says; only REBOOT clears them. Bus Watchdog (20 ms units) stops the
servo when the bus goes quiet and refuses goal writes until cleared. Torque on holds the present
position (Goal Position is set to it). Homing Offset shifts reported positions. Drive Mode bit 2
selects the time-based profile. Reverse direction and the non-position operating modes are not
simulated (the servo holds position in every mode).
"""

from __future__ import annotations

from enum import IntEnum

from firmware_sim.control_tables import MODELS, baud_code, items
from firmware_sim.bus_servo import BusServo
from firmware_sim.servo import SimContext, SimServoSpec

BOOT_TIME_S = 0.05          # a rebooting servo is deaf this long
TRACE_NAMES = {"Goal Position": "goal", "Torque Enable": "torque", "Profile Velocity": "velocity",
               "Moving Speed": "velocity", "Profile Acceleration": "acceleration"}
# Writes that change how the next move is profiled (the time-based profile depends on the distance).
PROFILE_ITEMS = {"Goal Position", "Profile Velocity", "Profile Acceleration", "Drive Mode", "Moving Speed",
                 "Torque Enable"}
HW_ERROR_BITS = {"voltage": 0x01, "overheat": 0x04, "encoder": 0x08, "shock": 0x10, "overload": 0x20}
# Protocol 1.0 reports hardware faults straight in the status error byte.
P1_ERROR_BITS = {"voltage": 0x01, "overheat": 0x04, "overload": 0x20}


class Err(IntEnum):
    """Protocol 2.0 status error numbers (the low 7 bits of ERR)."""
    NONE = 0
    RESULT_FAIL = 1
    INSTRUCTION = 2
    CRC = 3
    DATA_RANGE = 4
    DATA_LENGTH = 5
    DATA_LIMIT = 6
    ACCESS = 7


def trace_name(item_name: str) -> str:
    return TRACE_NAMES.get(item_name, item_name.lower().replace(" ", "_").replace("(", "_").replace(")", ""))


class DynamixelServo(BusServo):
    """One Dynamixel on the bus: control-table memory, the firmware's rules, and its horn."""
    units = "ticks"

    def __init__(self, ctx: SimContext, spec: SimServoSpec, bus_baud: int) -> None:
        if spec.model not in MODELS:
            raise KeyError(spec.model)
        super().__init__(ctx, spec, bus_baud, MODELS[spec.model], items(spec.model))
        self.owner: dict[int, str] = {}
        for name, it in self.items.items():
            for a in range(it.address, it.address + it.size):
                self.owner[a] = name
        self.protocol = self.info.protocol
        self.deaf_until = 0.0
        self.last_heard = 0.0
        self.registered: tuple[int, bytes] | None = None
        self.p1_error_bits = 0      # Protocol 1.0: hardware faults reported in every status's error byte
        self._factory_defaults(keep_id=False, keep_baud=False)
        self.set("ID", spec.id)
        code = baud_code(self.model, bus_baud)
        if code is not None:
            self.set("Baud Rate", code)
        self._ram_defaults()

    # -- memory ---------------------------------------------------------------------------------
    def get(self, name: str) -> int:
        it = self.items[name]
        return int.from_bytes(self.mem[it.address:it.address + it.size], "little",
                              signed=it.lo is not None and it.lo < 0)

    def set(self, name: str, value: int) -> None:
        it = self.items[name]
        self.mem[it.address:it.address + it.size] = (int(value) & ((1 << (8 * it.size)) - 1)).to_bytes(it.size, "little")

    def _factory_defaults(self, keep_id: bool, keep_baud: bool) -> None:
        kept = {n: self.get(n) for n, keep in (("ID", keep_id), ("Baud Rate", keep_baud)) if keep}
        for name, it in self.items.items():
            if it.address < self.info.eeprom_end:
                self.set(name, it.default)
        for name, value in kept.items():
            self.set(name, value)

    def _ram_defaults(self) -> None:
        for name, it in self.items.items():
            if it.address >= self.info.eeprom_end:
                self.set(name, it.default)
        self.motion.drive(None)
        self.registered = None
        self.p1_error_bits = 0
        self.set("Goal Position", self._raw_to_reported(self.motion.position))

    # -- plug state -----------------------------------------------------------------------------
    def listening(self, now: float) -> bool:
        """Powered, plugged, booted, and at the bus's baud rate."""
        if self.unplugged or now < self.deaf_until:
            return False
        return self.info.baud_codes.get(self.get("Baud Rate")) == self.bus_baud or (
            self.protocol == 1 and baud_code(self.model, self.bus_baud) == self.get("Baud Rate"))

    def heard(self, now: float, arrived: float | None = None) -> None:
        """An instruction for this servo arrived: feeds the Bus Watchdog. `arrived`: the earliest
        it can have come, when the simulator read it late (starved of CPU on a loaded machine);
        the watchdog judges the packet by that, as firmware reading its UART at once would."""
        self._watch(now if arrived is None else min(arrived, now))
        self.last_heard = now
        self.advance(now)

    def reboot(self, now: float) -> None:
        self.advance(now)
        self._ram_defaults()
        self.deaf_until = now + BOOT_TIME_S

    def factory_reset(self, option: int, now: float) -> None:
        self.advance(now)
        self._factory_defaults(keep_id=option in (0x01, 0x02), keep_baud=option == 0x02)
        self.reboot(now)

    def reset(self) -> None:
        self.reboot(self.ctx.now())

    # -- physics link ---------------------------------------------------------------------------
    def _offset(self) -> int:
        return self.get("Homing Offset") if self.has("Homing Offset") else 0

    def _raw_to_reported(self, raw: float) -> int:
        return round(raw) + self._offset()

    def reported_position(self) -> int:
        return self._raw_to_reported(self.motion.position)

    def _goal(self) -> int | None:
        return self.get("Goal Position")

    def _torque(self) -> bool:
        return bool(self.get("Torque Enable"))

    def _apply_profile(self) -> None:
        """Turn the profile registers into the motion model's speed and acceleration limits."""
        v_motor = self._no_load_speed()
        if self.protocol == 1:
            speed = self.get("Moving Speed") & 0x3FF
            v = speed * self.info.velocity_unit_rpm * self.info.ticks_per_rev / 60.0
            self.motion.v_max = v_motor if speed == 0 else min(v, v_motor)
            self.motion.a_max = self.info.max_accel_ticks_s2
            return
        pv, pa = self.get("Profile Velocity"), self.get("Profile Acceleration")
        if self.get("Drive Mode") & 0x04:      # time-based: PV = total ms, PA = acceleration ms
            distance = abs(self.motion.goal - self.motion.position) if self.motion.goal is not None else 0.0
            if pv == 0 or distance == 0:
                v, a = v_motor, self.info.max_accel_ticks_s2
            else:
                t_acc = min(pa, pv / 2) / 1000.0
                t_total = pv / 1000.0
                v = distance / max(t_total - t_acc, 1e-3)
                a = v / t_acc if t_acc > 0 else self.info.max_accel_ticks_s2
            self.motion.v_max = min(v, v_motor)
            self.motion.a_max = min(a, self.info.max_accel_ticks_s2)
            return
        v = pv * self.info.velocity_unit_rpm * self.info.ticks_per_rev / 60.0
        a = pa * self.info.accel_unit_rpm2 * self.info.ticks_per_rev / 3600.0
        self.motion.v_max = v_motor if pv == 0 else min(v, v_motor)
        self.motion.a_max = self.info.max_accel_ticks_s2 if pa == 0 else min(a, self.info.max_accel_ticks_s2)

    def advance(self, t: float) -> None:
        self._watch(t)
        self.motion.advance(t)

    def _watch(self, t: float) -> None:
        """The Bus Watchdog at time `t`: silent for longer than it allows, the servo stops."""
        if self.protocol == 2 and self._torque():
            wd = self.get("Bus Watchdog")
            if 0 < wd <= 127 and t - self.last_heard > wd * 0.02:
                self.expire_watchdog(self.last_heard + wd * 0.02)

    def expire_watchdog(self, at: float) -> None:
        """The watchdog runs out at `at`: the servo stops where it is (holding), flags it (the
        register reads 0xFF) and refuses goals until the watchdog is written again."""
        wd = self.get("Bus Watchdog")
        self.motion.advance(at)
        self.motion.drive(self.motion.position)   # stop where it is, keep holding
        self.set("Bus Watchdog", 0xFF)            # reads back as -1: expired
        self.ctx.trace.record(at, self.spec.id, "watchdog_expired", wd)

    def _refresh_live(self, now: float) -> None:
        """Bring the read-only live registers up to date before a read."""
        self.advance(now)
        m = self.motion
        if self.protocol == 2:
            self.set("Present Position", self.reported_position())
            rpm_units = m.velocity * 60.0 / (self.info.ticks_per_rev * self.info.velocity_unit_rpm)
            self.set("Present Velocity", int(rpm_units))
            self.set("Moving", int(m.moving))
            self.set("Realtime Tick", int(now * 1000) % 32768)
            self.set("Position Trajectory", self.get("Goal Position") if m.goal is not None else self.reported_position())
            self.set("Registered Instruction", int(self.registered is not None))
            effort = self._effort()
            self.set("Present PWM", round(effort * self.get("PWM Limit")))
            if self.has("Present Current"):
                self.set("Present Current", round(effort * self.get("Current Limit")))
            else:
                self.set("Present Load", round(effort * 1000))
            in_position = m.goal is not None and abs(m.goal - m.position) <= max(m.deadband, 1)
            self.set("Moving Status", int(in_position) | (int(m.moving) << 1))
        else:
            self.set("Present Position", self.reported_position())
            speed = min(1023, int(abs(m.velocity) * 60.0 / (self.info.ticks_per_rev * self.info.velocity_unit_rpm)))
            self.set("Present Speed", speed | (0x400 if m.velocity < 0 else 0))
            self.set("Moving", int(m.moving))
            self.set("Registered", int(self.registered is not None))
            effort = self._effort()
            self.set("Present Load", min(1023, round(abs(effort) * 1023)) | (0x400 if effort < 0 else 0))

    # -- hardware errors ------------------------------------------------------------------------
    def raise_hardware_error(self, kind: str) -> None:
        if kind not in HW_ERROR_BITS:
            raise ValueError(f"unknown hardware error {kind!r} (known: {', '.join(HW_ERROR_BITS)})")
        with self.ctx.lock:
            now = self.ctx.now()
            self.advance(now)
            bit = HW_ERROR_BITS[kind]
            if kind == "overheat":
                self.set("Present Temperature", self.get("Temperature Limit") + 1)
            if self.protocol == 2:
                self.set("Hardware Error Status", self.get("Hardware Error Status") | bit)
            else:
                self.p1_error_bits |= P1_ERROR_BITS.get(kind, 0)
            if self.get("Shutdown") & bit:
                self._torque_off(now)
            self.ctx.trace.record(now, self.spec.id, kind, bit)

    def alert(self) -> bool:
        return self.protocol == 2 and self.get("Hardware Error Status") != 0

    def _torque_off(self, now: float) -> None:
        self.set("Torque Enable", 0)
        self.motion.drive(None)

    # -- the firmware's read / write rules ------------------------------------------------------
    def read(self, address: int, length: int, now: float) -> tuple[Err, bytes]:
        if length == 0 or address + length > self.table_end:
            return Err.ACCESS, b""
        self._refresh_live(now)
        return Err.NONE, bytes(self.mem[address:address + length])

    def check_write(self, address: int, data: bytes) -> tuple[Err, list[tuple[str, int]]]:
        """Validate a write; (error, [(item name, value), ...]) without changing anything."""
        changes: list[tuple[str, int]] = []
        a, end = address, address + len(data)
        if not data:
            return Err.DATA_LENGTH, []
        while a < end:
            entry = self.by_address.get(a)
            if entry is None:
                return (Err.DATA_LENGTH if a in self.owner else Err.ACCESS), []
            name, it = entry
            if a + it.size > end:
                return Err.DATA_LENGTH, []
            if it.access != "RW":
                return Err.ACCESS, []
            if self.protocol == 2 and it.address < self.info.eeprom_end and self._torque():
                return Err.ACCESS, []
            raw = bytes(data[a - address:a - address + it.size])
            value = int.from_bytes(raw, "little", signed=it.lo is not None and it.lo < 0)
            lo, hi = it.lo, it.hi
            if name == "Goal Position":
                lo, hi = self._goal_limits()
            if (lo is not None and value < lo) or (hi is not None and value > hi):
                return Err.DATA_RANGE, []
            if name in ("Goal Position", "Profile Velocity", "Profile Acceleration", "Goal Velocity") \
                    and self.protocol == 2 and self.get("Bus Watchdog") == 0xFF:
                return Err.DATA_RANGE, []    # watchdog expired: goals refused until it is cleared
            if name == "Torque Enable" and value == 1 and self.alert():
                return Err.RESULT_FAIL, []   # a latched hardware error: only REBOOT recovers
            changes.append((name, value))
            a += it.size
        return Err.NONE, changes

    def _goal_limits(self) -> tuple[int, int]:
        if self.protocol == 1:
            return self.get("CW Angle Limit"), self.get("CCW Angle Limit")
        return self.get("Min Position Limit"), self.get("Max Position Limit")

    def apply_write(self, changes: list[tuple[str, int]], now: float) -> None:
        self.advance(now)
        for name, value in changes:
            self.set(name, value)
            self.ctx.trace.record(now, self.spec.id, trace_name(name), value)
            if name == "Torque Enable":
                if value:
                    self.p1_error_bits = 0
                    # Torque on holds where the horn is, so nothing jumps.
                    self.set("Goal Position", self.reported_position())
                    self.motion.drive(self.motion.position)
                else:
                    self.motion.drive(None)
            elif name == "Goal Position" and self._torque():
                self.motion.drive(value - self._offset())
            elif name == "Bus Watchdog":
                self.last_heard = now
        if any(name in PROFILE_ITEMS for name, _ in changes):
            self._apply_profile()
