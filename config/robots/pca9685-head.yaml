# A four-servo hobby-servo head on a PCA9685 16-channel PWM board (Adafruit 16-Channel Servo
# HAT / Bonnet / breakout, Waveshare Servo Driver HAT) on a Raspberry Pi's I2C pins.
#
# Units: microseconds of pulse width: 1500 = centred, 500..2500 the full range. The board sends
# pulses in steps of one count, 4.88 µs at 50 Hz. It reports nothing about the servos and powers
# up with every output off, so `animatronic calibrate` finds their range by jogging them gently
# to each end, and the first run after power-up moves each servo to neutral at its own speed.
# Servos on their own 5-6 V supply at the board's V+ terminal, never from the Pi's 5 V pin.
# More (wiring, address jumpers, enabling I2C, the i2c group) in docs/hardware.md.
name: pca9685-head
bus:
  kind: pca9685
  port: sim                # "i2c" on the hardware (/dev/i2c-<i2c_bus>), or "sim"
  i2c_bus: 1               # the Raspberry Pi's header pins 3 (SDA) and 5 (SCL)
  address: 0x40            # 0x40 with no address jumper bridged
  pwm_hz: 50               # analog servos want 50 Hz; digital ones take more
  # oscillator_hz: 25000000  # the chip's clock: set it if a scope shows 1500 µs off by more than 2 %
rate_hz: 50                # the servos take a new pulse only every 20 ms
lead_s: 0                  # extra offset only: shaping sends each servo's goals its own lag early
on_exit: hold              # release would stop the pulses and drop the jaw
# fapu: {MNS0: 22.3, MW0: 52.3}   # this face's FAP units in mm (nose base to lip line, corner to
                                  # corner) for FAP files; without it the adult averages shown
servos:
  jaw:
    id: 0                  # PCA9685 channel number (0-15)
    model: hobby           # hobby | hobby-fast | SG90 | MG90S | MG996R (calib/models.py; the simulator has them all)
    drive: {JO: 1.0}
    calibration:
      - [0.0, 1500]        # rest pose
      - [15.0, 1900]
    limits: [1450, 1950]
    neutral: 1500
    max_speed: 2000        # µs per second
  upper_lip:
    id: 1
    model: hobby-fast
    drive: {ULO: 1.0}
    calibration:           # reversed horn: a decreasing curve
      - [-2.0, 1600]
      - [0.0, 1500]
      - [5.0, 1250]
    limits: [1225, 1625]
    neutral: 1500
  lower_lip:
    id: 2
    model: hobby-fast
    # rides on the jaw: lower lip minus the jaw's share at the lip (about half of JO, which is
    # measured at the chin)
    drive: {LLO: 1.0, JO: -0.5}
    calibration:
      - [-5.0, 1250]
      - [0.0, 1500]
      - [6.0, 1775]
    limits: [1238, 1800]
    neutral: 1500
  lip_corners:
    id: 3
    model: hobby-fast
    drive: {LW: 1.0}
    calibration:
      - [-8.0, 1150]
      - [0.0, 1500]
      - [6.0, 1750]
    limits: [1125, 1775]
    neutral: 1500
