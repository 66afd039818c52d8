"""Every servo family's record is complete, and what it names exists (animatronic/families).

A new family is its record, its driver and its firmware: these checks run on every record the
registry finds, so a record with a field missing, a driver or firmware path that does not
resolve, a model without dynamics or a default the family itself refuses fails here.
"""

from __future__ import annotations

import dataclasses
import inspect
import math
import pkgutil

import pytest

import animatronic.families as families
from animatronic.bus.base import StreamingBus
from animatronic.families.record import BusKey, Family, ServoDynamics, ServoModel
from firmware_sim.family import SimFirmware
from firmware_sim.servo import SimServoSpec

NAMES = families.names()


def test_the_registry_finds_every_family_module():
    modules = {m.name for m in pkgutil.iter_modules(families.__path__)} - {"record", "hobby"}
    assert set(NAMES) == modules
    assert {"dynamixel", "maestro", "ssc32"} <= set(NAMES)
    assert list(NAMES) == sorted(NAMES)


def test_an_unknown_kind_is_no_family():
    assert families.find("can") is None and families.find(None) is None
    with pytest.raises(KeyError):
        families.get("can")


@pytest.mark.parametrize("kind", NAMES)
def test_the_record_is_complete(kind):
    fam = families.get(kind)
    assert isinstance(fam, Family) and fam.name == kind
    for f in dataclasses.fields(Family):
        value = getattr(fam, f.name)
        # optional hooks: None where the family has nothing to check
        assert value is not None or f.name in ("default_baud", "bauds", "check_options", "units_ceiling"), f.name
        if isinstance(value, str):
            assert value, f"{kind}: {f.name} is empty"
    assert fam.ids.lo >= 0 and fam.ids.hi >= fam.ids.lo
    assert fam.ids.label and fam.ids.word and fam.ids.sim_word
    if fam.bauds is not None:
        assert fam.default_baud in fam.bauds
    assert fam.hold_frames >= 0 and fam.pulse_wait_s >= 0
    assert fam.sim_baud > 0
    for key in fam.bus_keys:
        assert isinstance(key, BusKey) and key.name not in ("kind", "port", "baud")
        assert key.parse(key.default) == key.default       # the default passes its own check
        assert key.refused
    defaults = {k.name: k.default for k in fam.bus_keys}
    if fam.check_options is not None:                      # the defaults pass the cross-checks
        assert fam.check_options(defaults) is None
    if fam.units_ceiling is not None:                      # and leave every model its full reach
        assert all(fam.units_ceiling(defaults) >= m.units_max for m in fam.models)


@pytest.mark.parametrize("kind", NAMES)
def test_every_model_has_its_reach_and_dynamics(kind):
    fam = families.get(kind)
    assert fam.models, kind
    assert set(fam.dynamics) == {m.name for m in fam.models}
    assert len({m.name for m in fam.models}) == len(fam.models)
    for m in fam.models:
        assert isinstance(m, ServoModel) and m.kind == kind
        assert m.units_min < m.units_max and m.no_load_speed > 0
        assert 0 < m.jog_fine < m.jog_coarse and m.margin > 0
        assert m.unit_name == fam.unit and m.dynamics is fam.dynamics[m.name]
        d = fam.dynamics[m.name]
        assert isinstance(d, ServoDynamics)
        assert all(math.isfinite(getattr(d, k)) for k in ServoDynamics.KEYS)
        assert 0 < d.speed <= m.no_load_speed and d.accel > 0 and 0 <= d.lag_s < 0.5
        assert 0 <= d.deadband < m.units_max - m.units_min
        if m.model_number:
            assert fam.by_model_number(m.model_number) == m.name


@pytest.mark.parametrize("kind", NAMES)
def test_the_driver_is_found_by_name(kind):
    fam = families.get(kind)
    driver = fam.driver_class()
    assert issubclass(driver, StreamingBus)
    # open_bus calls it so: every driver takes the same arguments.
    assert list(inspect.signature(driver.from_config).parameters) == ["port", "bus_config", "names",
                                                                      "trace_path"]
    assert fam.driver.startswith("animatronic.bus.")


@pytest.mark.parametrize("kind", NAMES)
def test_the_firmware_takes_the_default_servo_of_every_model(kind):
    fam = families.get(kind)
    firmware = fam.firmware_class()
    assert issubclass(firmware, SimFirmware) and fam.firmware.startswith("firmware_sim.")
    fw = firmware(fam)
    protocols = {p for m in fam.models for p in m.protocols} or {None}
    for protocol in protocols:
        model = fam.sim_model(protocol)
        assert fam.model(model) is not None, f"{kind}: the simulator's default {model} is no model"
        reach = fw.reach(SimServoSpec(id=fam.ids.lo, model=model))
        assert reach is not None
        fw.check([SimServoSpec(id=fam.ids.lo, model=model)], protocol, fam.sim_baud)


@pytest.mark.parametrize("kind", NAMES)
def test_the_defaults_are_what_the_family_accepts(kind):
    fam = families.get(kind)

    @dataclasses.dataclass
    class Bus:
        kind: str
        baud: int | None
        protocol: int | None

    bus = Bus(kind, fam.default_baud, (fam.bus_key("protocol").default if fam.bus_key("protocol") else None))
    assert fam.neutral_speed(bus) > 0
    assert fam.silence_hint(bus).startswith("; tried")
