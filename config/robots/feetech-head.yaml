# A five-servo Feetech lip head: STS3215 bus servos (the servos of LeRobot's SO-100 arms) at 1 Mbaud.
#
# The same face and channels as dynamixel-head.yaml. Copy this file for your own head, then run
#     animatronic calibrate --robot my-head.yaml --port /dev/ttyUSB0
# to measure each servo's range, curve, speed and lag; `animatronic check my-head.yaml --port
# /dev/ttyUSB0` pings every servo and compares its model with the file (docs/hardware.md says how
# to give each servo its ID: they all leave the factory as ID 1).
#
# Units: Feetech position steps (STS: 4096 per turn, 2048 = horn centred).
# Channels (mm, from the rest pose, docs/model.md): ULO upper lip opening, LLO lower lip opening
# (includes the jaw), ULP/LLP upper/lower lip protrusion, LW lip width, JO jaw opening.
name: feetech-head
bus:
  kind: feetech            # dynamixel | maestro | ssc32 | feetech
  port: sim                # a device path (/dev/ttyUSB0, /dev/ttyACM0, COM3) or "sim" for the simulator
  baud: 1000000            # must match the servos' Baud_Rate (STS factory default: 1000000)
  protocol: sts            # sts: STS/SMS series (STS3215, STS3032, STS3250); scs: SCS series (SCS0009)
rate_hz: 100               # streaming rate, frames per second
lead_s: 0                  # extra offset only: shaping sends each servo's goals its own lag early
on_exit: hold              # hold: keep torque at neutral on exit; release: go limp after reaching neutral
servos:
  jaw:
    id: 1
    model: STS3215
    drive: {JO: 1.0}       # servo displacement (mm) = sum of weight * channel
    calibration:           # measured (mm, steps) pairs; linear between, clamped outside
      - [0.0, 2048]        # rest pose: mouth closed
      - [8.0, 2300]
      - [16.0, 2560]
    limits: [1990, 2600]   # never commanded outside these, whatever the input
    neutral: 2048          # the pose at start, exit and on faults
  upper_lip:
    id: 2
    model: STS3215
    drive: {ULO: 1.0}
    calibration:           # mounted reversed: raising the lip lowers the steps (a decreasing curve)
      - [-2.0, 2200]
      - [0.0, 2048]
      - [6.0, 1700]
    limits: [1650, 2250]
    neutral: 2048
  lower_lip:
    id: 3
    model: STS3215
    # Rides on the jaw: LLO contains the jaw's opening, and the jaw carries the lower lip by
    # about half of JO (it sits half-way from the hinge to the chin), so the servo moves by the rest.
    drive: {LLO: 1.0, JO: -0.5}
    calibration:
      - [-5.0, 1740]
      - [0.0, 2048]
      - [6.0, 2420]
    limits: [1700, 2460]
    neutral: 2048
  lip_corners:
    id: 4
    model: STS3215
    drive: {LW: 1.0}       # spreading positive, rounding negative
    calibration:
      - [-8.0, 1600]
      - [0.0, 2048]
      - [6.0, 2380]
    limits: [1560, 2420]
    neutral: 2048
  protrusion:
    id: 5
    model: STS3215
    drive: {ULP: 0.5, LLP: 0.5}   # one servo pushes both lips forward: their mean
    calibration:
      - [-2.0, 1950]
      - [0.0, 2048]
      - [8.0, 2450]
    limits: [1900, 2500]
    neutral: 2048
