"""PCA9685 16-channel PWM board (Adafruit servo HAT / Bonnet, Waveshare HAT): hobby servos on
I2C, positions in µs.

An I2C device, not a serial line: the robot file gives `i2c_bus` (/dev/i2c-N), `address` (the
board's jumpers, 0x40-0x7F), `pwm_hz` and `oscillator_hz` instead of a baud rate, and `port` is
`sim`, `i2c` (the node of `i2c_bus`) or a /dev/i2c-N path. A frame's pulse widths are taken at the
I2C STOP, held for the frame (half a frame late, like a Maestro at speed 0) and go out from the
start of the board's next PWM period: half of one on average (20 ms at the usual 50 Hz). Its
simulated board lives in the client's process (smbus2 opens nothing but the kernel's i2c-dev, so
no pseudo-terminal can stand in for one): `animatronic sim` has none.
"""

from __future__ import annotations

from typing import Any

from animatronic.families import hobby
from animatronic.families.record import BusKey, Family, IdRange

SCALE = 1
MODELS = hobby.models("pca9685", SCALE)
#: Reserved by the chip: the All Call address (0x70, on by default) and 0x78, 0x7C.
RESERVED = (0x70, 0x78, 0x7C)


def _i2c_bus(value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= 255:
        raise ValueError(f"must be the number N of /dev/i2c-N, not {value!r}")
    return value


def _address(value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not 0x40 <= value <= 0x7F:
        raise ValueError(f"must be the board's 7-bit address 0x40-0x7F (set by its A0-A5 jumpers), "
                         f"not {value!r}")
    if value in RESERVED:
        raise ValueError(f"0x{value:02X} is an address every PCA9685 answers (All Call / reserved): "
                         "bridge the jumpers for another")
    return value


def _hz(lo: float, hi: float):
    def parse(value: Any) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not lo <= value <= hi:
            raise ValueError(f"must be a number of Hz from {lo:g} to {hi:g}, not {value!r}")
        return float(value)
    return parse


#: The PWM counter's steps per period and the oscillator a board has unless told otherwise.
COUNTS = 4096
NOMINAL_OSC_HZ = 25_000_000.0


def prescale(pwm_hz: float, oscillator_hz: float = NOMINAL_OSC_HZ) -> int | None:
    """PRE_SCALE for `pwm_hz`: round(f_osc / (4096 f)) - 1 (datasheet 7.3.5), or None when that
    is outside the 3..255 the register takes."""
    value = round(oscillator_hz / (COUNTS * pwm_hz)) - 1
    return value if 3 <= value <= 255 else None


def pwm_range_message(pwm_hz: float, oscillator_hz: float) -> str:
    """Why `pwm_hz` is refused: the range of PWM frequencies PRE_SCALE 3..255 gives at `oscillator_hz`."""
    low, high = oscillator_hz / (COUNTS * 256.5), oscillator_hz / (COUNTS * 3.5)
    return (f"{pwm_hz:g} Hz is outside what a PCA9685 at {oscillator_hz / 1e6:g} MHz can generate "
            f"({low:.0f}-{high:.0f} Hz)")


def period_us(options: Any) -> float | None:
    """The PWM period the board really runs at with these options (PRE_SCALE is an integer)."""
    p = prescale(options["pwm_hz"], options["oscillator_hz"])
    return None if p is None else COUNTS * (p + 1) * 1e6 / options["oscillator_hz"]


def _check_options(options: Any) -> tuple[str, str] | None:
    # Family.check_options: pwm_hz and oscillator_hz are each in range alone, not always together.
    if prescale(options["pwm_hz"], options["oscillator_hz"]) is None:
        return "pwm_hz", pwm_range_message(options["pwm_hz"], options["oscillator_hz"])
    return None


def _units_ceiling(options: Any) -> float | None:
    # A pulse must end before the period does: one count short of it is the longest there is.
    period = period_us(options)
    return None if period is None else period * (COUNTS - 1) / COUNTS


def _options(bus: Any) -> dict:
    return {**{k.name: k.default for k in BUS_KEYS}, **(getattr(bus, "options", None) or {})}


def silence_hint(bus: Any) -> str:
    o = _options(bus)
    return (f"; tried address 0x{o['address']:02X} on I2C bus {o['i2c_bus']}: nothing acknowledges it: "
            f"check SDA, SCL, VCC and GND, the address jumpers (bus.address), and "
            f"`i2cdetect -y {o['i2c_bus']}`")


_REFUSED = "only an I2C (pca9685) bus has this key"
BUS_KEYS = (
    BusKey("i2c_bus", 1, _i2c_bus, _REFUSED),
    BusKey("address", 0x40, _address, _REFUSED),
    BusKey("pwm_hz", 50.0, _hz(24.0, 1526.0), _REFUSED),           # PRE_SCALE 255..3 at 25 MHz
    BusKey("oscillator_hz", 25_000_000.0, _hz(1e6, 50e6), _REFUSED),
)

FAMILY = Family(
    name="pca9685",
    title="PCA9685",
    unit="µs",
    driver="animatronic.bus.pca9685:Pca9685Bus",
    firmware="firmware_sim.pca9685_bus:Pca9685Sim",
    ids=IdRange(0, 15, label="channel number", word="channel", sim_word="channel"),
    default_baud=None,     # I2C: the clock is the kernel's (dtparam=i2c_arm_baudrate on a Pi)
    bauds=None,
    bus_keys=BUS_KEYS,
    neutral_speed=lambda bus: 500.0,       # 500 µs/s, ~45 deg/s on a 180 deg servo
    silence_hint=silence_hint,
    hold_frames=0.5,
    pulse_wait_s=0.5 * hobby.PULSE_PERIOD_S,
    models=MODELS,
    dynamics=hobby.dynamics(MODELS, SCALE),
    sim_baud=100_000,      # the I2C clock the simulated bus times its transfers at (a Pi's default)
    sim_model=lambda protocol: "hobby",
    doc=__doc__ or "",
    check_options=_check_options,
    units_ceiling=_units_ceiling,
)
