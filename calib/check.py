"""What `animatronic check` reports: the servo table of a robot file, and a comparison with the bus.

The table says, per servo, what drives it and what its limits mean in millimetres (through the
inverse calibration curve), so a user sees at once whether a range is plausible; the reach report
(calib.reach) says what the head can do within its limits, and warns only where something is wrong
or surprising. With a bus, each servo is pinged and its model number (and, for Dynamixel, the position limits in its control table)
compared with the file.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from calib.robot import Robot
from calib.reach import APERTURE, JAW, head_reach
from calib.transmission import Calibration


def format_drive(drive: dict[str, float]) -> str:
    """`{LLO: 1, JO: -1}` -> `LLO-JO`; other weights as `0.5*ULP+0.5*LLP`."""
    out = ""
    for ch, w in drive.items():
        if w == 0.0:
            continue
        sign = "-" if w < 0 else ("+" if out else "")
        mag = abs(w)
        out += f"{sign}{ch}" if mag == 1.0 else f"{sign}{mag:g}*{ch}"
    return out


def servo_table(robot: Robot, cal: Calibration | None = None) -> str:
    """A fixed-width table of the servos: id, model, drive, limits (units), mm at the limits, neutral.

    The mm at a limit is the inverse curve there, clamped at the curve's ends (a limit beyond the
    last point is a normal safety margin: commands stop at the curve's end)."""
    cal = cal or Calibration(robot)
    unit = next(iter(robot.servos.values())).spec.unit_name
    header = ("servo", "id", "model", "drive", f"limits ({unit})", "mm at lo", "mm at hi", "neutral", "neutral mm")
    rows: list[tuple[str, ...]] = []
    for i, name in enumerate(cal.servo_names):
        s = robot.servos[name]
        mm = cal.servo_to_mm(i, np.array([s.limits[0], s.limits[1], s.neutral], dtype=float))
        rows.append((name, str(s.id), s.model, format_drive(s.drive), f"{s.limits[0]}..{s.limits[1]}",
                     f"{mm[0]:+.2f}", f"{mm[1]:+.2f}", str(s.neutral), f"{mm[2]:+.2f}"))
    widths = [max(len(h), *(len(r[k]) for r in rows)) for k, h in enumerate(header)]
    right = {1, 5, 6, 7, 8}

    def fmt(cells: tuple[str, ...]) -> str:
        return "  ".join(c.rjust(w) if k in right else c.ljust(w) for k, (c, w) in enumerate(zip(cells, widths))).rstrip()

    return "\n".join([fmt(header), fmt(tuple("-" * w for w in widths))] + [fmt(r) for r in rows])


def _mm(x: float) -> str:
    """Millimetres as a person writes them: 0, 7.6, -2.25."""
    text = f"{x:.2f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def reach_report(robot: Robot, cal: Calibration | None = None) -> tuple[list[str], list[str]]:
    """(lines, warnings): per servo the mm the limits leave; the lips' smallest aperture, the jaw's
    largest opening and whether the lips can close. Warnings only for what is wrong or surprising:
    limits that leave nothing of a curve, a rest pose out of reach, lips that cannot close."""
    cal = cal or Calibration(robot)
    reach = head_reach(cal)
    lines: list[str] = []
    warnings: list[str] = []
    width = max(len(t.name) for t in reach.travel) + 1
    for t in reach.travel:
        s = robot.servos[t.name]
        drive = format_drive(s.drive)
        note = (f" (the curve spans {_mm(t.curve_mm[0])} .. {_mm(t.curve_mm[1])} mm; the limits narrow it)"
                if t.narrowed and t.units is not None else "")
        lines.append(f"{t.name + ':':<{width}} {_mm(t.mm[0])} .. {_mm(t.mm[1])} mm of {drive} within limits{note}")
        if t.units is None:
            umin, umax = min(u for _, u in s.calibration), max(u for _, u in s.calibration)
            warnings.append(f"servo '{t.name}': the limits {s.limits[0]}..{s.limits[1]} leave nothing of its "
                            f"calibration curve ({umin}..{umax}): it never moves from {_mm(t.mm[0])} mm")
        elif not t.reaches_rest():
            at = min(max(0.0, t.mm[0]), t.mm[1])
            warnings.append(f"servo '{t.name}': the rest pose (0 mm) is out of reach: within the limits it moves "
                            f"through {_mm(t.mm[0])} .. {_mm(t.mm[1])} mm of {drive}, so at rest it stays at {_mm(at)} mm")
    aperture = "+".join(APERTURE)
    if reach.min_aperture is None:
        lines.append(f"lips: no servo pins down the aperture {aperture}")
    elif reach.can_close:
        jaw = (f" (with the jaw open up to {_mm(reach.closure_max_jaw)} mm)"
               if reach.closure_max_jaw is not None else "")
        lines.append(f"lips: the smallest aperture {aperture} is {_mm(reach.min_aperture)} mm: they can close{jaw}")
    else:
        lips = [f"'{t.name}' reaches {_mm(t.mm[0])} .. {_mm(t.mm[1])} mm of {format_drive(robot.servos[t.name].drive)}"
                for t in reach.travel if set(robot.servos[t.name].drive) & set(APERTURE)]
        lines.append(f"lips: the smallest aperture {aperture} is {_mm(reach.min_aperture)} mm: they cannot close")
        warnings.append(f"the lips cannot close within the limits: the smallest aperture {aperture} is "
                        f"{_mm(reach.min_aperture)} mm" + (f" ({'; '.join(lips)})" if lips else " (no servo drives them)"))
    if reach.max_jaw is not None:
        lines.append(f"jaw: opens up to {_mm(reach.max_jaw)} mm of {JAW}")
    return lines, warnings


def robot_summary(robot: Robot, port: str | None = None) -> str:
    b = robot.bus if port is None else dataclasses.replace(robot.bus, port=port)
    proto = f", protocol {b.protocol}" if b.protocol is not None else ""
    line = f"{b.baud} baud{proto}"
    if not b.baud:      # a bus with no line rate (I2C): the family's own bus keys instead
        line = ", ".join(f"{k} " + (f"0x{v:02X}" if k == "address" else f"{v:.10g}") for k, v in b.options.items())
    return (f"robot '{robot.name}' ({robot.path}): {b.kind} bus on {b.port}, {line}; "
            f"{robot.rate_hz:g} Hz, lead {robot.lead_s:g} s, on exit: {robot.on_exit}; "
            f"{len(robot.servos)} servo{'s' if len(robot.servos) != 1 else ''}"
            + ("".join(f"; {k} {v:g} mm" for k, v in robot.fapu.items()) if robot.fapu else ""))


@dataclass
class BusFinding:
    """One line of `check --port`: what the bus said about one servo, and whether it matches."""
    servo: str
    ok: bool
    text: str


def compare_with_bus(robot: Robot, pings: dict[int, int | None],
                     device_limits: dict[int, tuple[int, int]] | None = None) -> list[BusFinding]:
    """Compare what the bus reported (model numbers per id; Dynamixel control-table limits) with the file."""
    from calib import models
    out: list[BusFinding] = []
    for name, s in robot.servos.items():
        number = pings.get(s.id)
        if number is None:
            out.append(BusFinding(name, False, f"id {s.id} does not answer"))
            continue
        if s.spec.model_number and number != s.spec.model_number:
            found = models.by_model_number(number, robot.bus.kind) or f"model number {number}"
            out.append(BusFinding(name, False, f"id {s.id} is a {found}, the file says {s.model} "
                                               f"(model number {s.spec.model_number})"))
            continue
        text = (f"id {s.id} answers, model {s.model}" if s.spec.model_number
                else f"channel {s.id}: the controller answers (a hobby servo itself reports nothing)")
        lim = None if device_limits is None else device_limits.get(s.id)
        if device_limits is not None and lim is None:
            out.append(BusFinding(name, False, f"{text}, but its control-table position limits cannot be "
                                               "read (no reply): they could not be compared with the file's"))
            continue
        if lim is not None:
            lo, hi = lim
            if s.limits[0] < lo or s.limits[1] > hi:
                out.append(BusFinding(name, False, f"{text}, but its control-table position limits "
                                                   f"{lo}..{hi} do not contain the file's {s.limits[0]}..{s.limits[1]}"))
                continue
            text += f", control-table limits {lo}..{hi}"
        out.append(BusFinding(name, True, text))
    return out
