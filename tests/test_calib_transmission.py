"""`Calibration`: the drive mix, the measured curve, the limits, the inverse; and, for any valid robot
file and any trajectory (huge, NaN, infinite, empty), outputs within the limits and never NaN."""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from animatronic.errors import ConfigError
from animatronic.paths import shipped
import animatronic.families as families
from calib import models
from calib.robot import Robot, load_robot
from calib.reach import servo_travel
from calib.transmission import Calibration

CHANNELS = ("ULO", "LLO", "ULP", "LLP", "LW", "JO")


def head() -> Robot:
    return load_robot(shipped("robots", "dynamixel-head.yaml"), channels=CHANNELS)


def frame(**mm: float) -> np.ndarray:
    return np.array([[mm.get(c, 0.0) for c in CHANNELS]])


def test_exact_at_calibration_points_for_every_shipped_robot() -> None:
    for name in ("dynamixel-head", "maestro-head", "ssc32-head"):
        robot = load_robot(shipped("robots", f"{name}.yaml"), channels=CHANNELS)
        cal = Calibration(robot)
        for i, sname in enumerate(cal.servo_names):
            s = robot.servos[sname]
            mm = np.array([p[0] for p in s.calibration])
            units = np.array([p[1] for p in s.calibration])
            assert np.array_equal(cal.servo_to_device(i, mm), units)
            assert np.array_equal(cal.servo_to_mm(i, units), mm)


def test_linear_between_points_and_rounding() -> None:
    cal = Calibration(head())
    jaw = cal.servo_names.index("jaw")
    # jaw: [0, 2048] [8, 2300] [16, 2560]: at 4 mm 2048 + 126 = 2174; at 12 mm 2300 + 130 = 2430
    out = cal.to_device(np.vstack([frame(JO=4.0), frame(JO=12.0), frame(JO=1.0)]))
    assert out[:, jaw].tolist() == [2174, 2430, 2080]    # 1 mm: 2048 + 31.5 -> 2080 (half to even)
    assert out.dtype == np.int64


def test_drive_mix_lower_lip_rides_on_the_jaw() -> None:
    cal = Calibration(head())
    lower = cal.servo_names.index("lower_lip")
    prot = cal.servo_names.index("protrusion")
    # LLO 6 with the jaw open 8 (drive LLO - 0.5 JO): the lower-lip servo moves 6 - 4 = 2 mm:
    # 2048 + 2 * 372 / 6 = 2172
    out = cal.to_device(frame(LLO=6.0, JO=8.0, ULP=2.0, LLP=6.0))
    assert out[0, lower] == 2172
    # protrusion = mean of ULP and LLP = 4 mm: 2048 + 4 * 402 / 8 = 2249
    assert out[0, prot] == 2249
    disp, broken = cal.displacement(frame(LLO=6.0, JO=8.0))
    assert disp[0, lower] == pytest.approx(2.0) and not broken.any()


def test_reversed_servo_is_a_decreasing_curve() -> None:
    cal = Calibration(head())
    up = cal.servo_names.index("upper_lip")   # [-2, 2200] [0, 2048] [6, 1700]
    out = cal.to_device(np.vstack([frame(ULO=3.0), frame(ULO=-1.0), frame(ULO=50.0), frame(ULO=-50.0)]))
    assert out[:, up].tolist() == [1874, 2124, 1700, 2200]
    assert cal.to_mm(out)[:, up].tolist() == pytest.approx([3.0, -1.0, 6.0, -2.0])


def test_clamps_at_curve_ends_then_limits() -> None:
    cal = Calibration(head())
    out = cal.to_device(np.vstack([frame(JO=1e6), frame(JO=-1e6)]))
    jaw = cal.servo_names.index("jaw")
    assert out[:, jaw].tolist() == [2560, 2048]          # curve ends, inside the limits [1990, 2600]


def test_nan_and_inf_go_to_neutral_only_for_the_servos_they_drive() -> None:
    cal = Calibration(head())
    out = cal.to_device(frame(JO=math.nan, ULO=3.0, LW=math.inf))
    names = cal.servo_names
    assert out[0, names.index("jaw")] == 2048
    assert out[0, names.index("lower_lip")] == 2048      # LLO - JO: JO is NaN
    assert out[0, names.index("lip_corners")] == 2048
    assert out[0, names.index("upper_lip")] == 1874      # unaffected


def test_single_frame_and_empty() -> None:
    cal = Calibration(head())
    one = cal.to_device(frame(JO=8.0)[0])
    assert one.shape == (5,) and one[0] == 2300
    empty = cal.to_device(np.zeros((0, 6)))
    assert empty.shape == (0, 5) and empty.dtype == np.int64
    with pytest.raises(ValueError):
        cal.to_device(np.zeros((3, 5)))


def test_clamp_and_neutral() -> None:
    cal = Calibration(head())
    assert cal.neutral.tolist() == [2048] * 5
    out = cal.clamp(np.array([[0, 5000, 2000.4, math.nan, math.inf]]))
    assert out.tolist() == [[1990, 2250, 2000, 2048, 2048]]
    assert cal.limits.tolist()[0] == [1990, 2600]


def test_channel_order_of_the_trajectory() -> None:
    robot = head()
    rev = tuple(reversed(CHANNELS))
    cal = Calibration(robot, channels=rev)
    assert cal.to_device(np.array([[8.0, 0, 0, 0, 0, 0]]))[0, 0] == 2300   # JO first now
    with pytest.raises(ConfigError, match="servo 'jaw': drive: channel 'JO' is not among"):
        Calibration(robot, channels=("ULO", "LLO"))


def test_to_mm_nan_stays_nan() -> None:
    cal = Calibration(head())
    mm = cal.to_mm(np.array([[math.nan, 2048, 2048, 2048, 2048]]))
    assert math.isnan(mm[0, 0]) and mm[0, 1] == 0.0


# ------------------------------------------------------------------ property-based: any robot file

@st.composite
def servo_docs(draw: st.DrawFn, kind: str, sid: int, protocol: int | None) -> dict:
    name = draw(st.sampled_from([m for m in models.models_for(kind)
                                 if protocol is None or protocol in models.lookup(kind, m).protocols]))
    spec = models.lookup(kind, name)
    n = draw(st.integers(2, 5))
    units = sorted(draw(st.sets(st.integers(spec.units_min + 1, spec.units_max - 1), min_size=n, max_size=n)))
    mm = sorted(draw(st.sets(st.floats(-30, 30, allow_nan=False).map(lambda x: round(x, 3)),
                             min_size=n, max_size=n)))
    if draw(st.booleans()):
        units = units[::-1]                    # a reversed servo
    if draw(st.booleans()):
        mm, units = mm[::-1], units[::-1]      # points written high to low
    if draw(st.booleans()):                   # limits around the curve (a safety margin) ...
        lo = draw(st.integers(spec.units_min, min(units)))
        hi = draw(st.integers(max(units), spec.units_max))
    else:                                      # ... or anywhere: narrower than the curve, even beside it
        lo, hi = sorted(draw(st.sets(st.integers(spec.units_min, spec.units_max), min_size=2, max_size=2)))
    chans = draw(st.lists(st.sampled_from(CHANNELS), min_size=1, max_size=3, unique=True))
    weights = [draw(st.floats(-3, 3, allow_nan=False).filter(lambda w: abs(w) > 1e-3)) for _ in chans]
    doc = {"id": sid, "model": name, "drive": dict(zip(chans, weights)),
           "calibration": [[a, b] for a, b in zip(mm, units)], "limits": [lo, hi]}
    if draw(st.booleans()):
        doc["neutral"] = draw(st.integers(lo, hi))
    return doc


@st.composite
def robot_files(draw: st.DrawFn) -> Robot:
    kind = draw(st.sampled_from(models.BUS_KINDS))
    protocol = draw(st.sampled_from([1, 2])) if kind == "dynamixel" else None
    n = draw(st.integers(1, 4))
    ids = draw(st.lists(st.integers(0, min(20, families.get(kind).ids.hi)), min_size=n, max_size=n, unique=True))
    bus = {"kind": kind, "port": "sim"} | ({"protocol": protocol} if protocol else {})
    doc = {"name": "prop", "bus": bus,
           "servos": {f"s{k}": draw(servo_docs(kind, i, protocol)) for k, i in enumerate(ids)}}
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "robot.yaml"
        path.write_text(yaml.safe_dump(doc, sort_keys=False))
        return load_robot(path, channels=CHANNELS)


wild_floats = st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                        st.sampled_from([0.0, 1e308, -1e308, 5e-324, math.nan, math.inf, -math.inf]))


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(robot=robot_files(), values=arrays(np.float64, st.tuples(st.integers(0, 12), st.just(6)), elements=wild_floats))
def test_any_input_any_robot_stays_within_limits(robot: Robot, values: np.ndarray) -> None:
    cal = Calibration(robot)
    out = cal.to_device(values)
    assert out.shape == (values.shape[0], len(robot.servos)) and out.dtype == np.int64
    assert np.all(out >= cal.lo) and np.all(out <= cal.hi)
    back = cal.to_mm(out)
    assert np.all(np.isfinite(back))
    # A frame whose driving channels are not all finite sends that servo to neutral.
    for i, name in enumerate(cal.servo_names):
        used = [CHANNELS.index(c) for c in robot.servos[name].drive]
        bad = ~np.all(np.isfinite(values[:, used]), axis=1)
        assert np.all(out[bad, i] == cal.neutral[i])


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(robot=robot_files(), data=st.data())
def test_round_trip_inside_the_calibrated_range(robot: Robot, data: st.DataObject) -> None:
    cal = Calibration(robot)
    for i, name in enumerate(cal.servo_names):
        s = robot.servos[name]
        travel = servo_travel(cal, i)          # the mm the limits leave of the curve
        if travel.units is None:               # limits beside the curve: it always sits at one limit
            units = cal.servo_to_device(i, np.linspace(-2000, 2000, 9))
            assert len(set(units.tolist())) == 1 and units[0] in s.limits
            continue
        mm_lo, mm_hi = travel.mm
        x = np.array(data.draw(st.lists(st.floats(mm_lo, mm_hi), min_size=1, max_size=20)))
        units = cal.servo_to_device(i, x)
        back = cal.servo_to_mm(i, units)
        # rounding to an integer unit moves at most half a unit: at most 0.5 / slope mm
        tol = 0.5 / np.min(np.abs(cal.units_per_mm(i))) + 1e-9
        assert np.all(np.abs(back - x) <= tol)


@st.composite
def edge_robots(draw: st.DrawFn) -> Robot:
    """Robot files at the edges of what the loader accepts: points anywhere within +-1000 mm and as
    close as it allows, weights up to +-1000."""
    n = draw(st.integers(2, 4))
    start = draw(st.floats(-1000, 999))
    gaps = draw(st.lists(st.sampled_from([1e-6, 2e-6, 1e-3, 0.5, 50.0]), min_size=n - 1, max_size=n - 1))
    mm = [start]
    for g in gaps:
        mm.append(min(1000.0, mm[-1] + g))
    if len(set(mm)) != n or any(b - a < 1e-6 for a, b in zip(mm, mm[1:])):
        mm = [start + k * 1e-3 for k in range(n)]
    units = sorted(draw(st.sets(st.integers(1, 4094), min_size=n, max_size=n)))
    if draw(st.booleans()):
        units = units[::-1]
    weights = draw(st.lists(st.floats(-1000, 1000).filter(lambda w: w != 0.0), min_size=2, max_size=2))
    doc = {"name": "edge", "bus": {"kind": "dynamixel", "port": "sim", "protocol": 2},
           "servos": {"s": {"id": 1, "model": "XL330-M288-T", "drive": {"JO": weights[0], "LLO": weights[1]},
                            "calibration": [[a, b] for a, b in zip(mm, units)], "limits": [0, 4095]}}}
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "robot.yaml"
        path.write_text(yaml.safe_dump(doc, sort_keys=False))
        return load_robot(path, channels=CHANNELS)


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(robot=edge_robots(), values=arrays(np.float64, st.tuples(st.integers(0, 8), st.just(6)), elements=wild_floats))
def test_edge_robots_stay_on_their_curve_and_never_warn(robot: Robot, values: np.ndarray) -> None:
    cal = Calibration(robot)
    # No overflow, division or invalid operation reaches the user as a RuntimeWarning (numpy
    # ignores underflow by default, so it is no warning).
    with np.errstate(over="raise", invalid="raise", divide="raise"):
        out = cal.to_device(values)
    units = [u for _, u in robot.servos["s"].calibration]
    assert np.all(out >= min(units)) and np.all(out <= max(units))


def test_a_curve_too_steep_for_floats_still_stays_on_the_curve() -> None:
    # Built past the loader (which refuses points this close): the transmission itself still never
    # leaves the curve's range, whatever the interpolation's arithmetic does with an infinite slope.
    import dataclasses
    robot = head()
    jaw = dataclasses.replace(robot.servos["jaw"], calibration=[(0.0, 2100), (1e-320, 2500)])
    cal = Calibration(dataclasses.replace(robot, servos={"jaw": jaw}))
    out = cal.to_device(np.array([frame(JO=x)[0] for x in (0.0, 5e-321, 1e-320, -1.0, 1.0, math.nan)]))
    assert np.all((out[:5, 0] >= 2100) & (out[:5, 0] <= 2500)), out[:, 0]
    assert out[[0, 2, 3, 4], 0].tolist() == [2100, 2500, 2100, 2500]    # exact at the points, clamped outside
    assert out[5, 0] == 2048                                            # NaN: neutral
