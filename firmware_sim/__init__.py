"""The simulated servo bus: Dynamixel (Protocol 1.0 and 2.0), Feetech (STS and SCS), Pololu Maestro
and Lynxmotion SSC-32 firmware serving a real pseudo-terminal, with servo physics, faults on demand and a trace.

    from firmware_sim import start_sim, SimServoSpec
    with start_sim("dynamixel", [SimServoSpec(id=1, model="XL330-M288-T", position=2048)]) as sim:
        ...  # open sim.port with dynamixel_sdk.PortHandler or serial.Serial
        sim.servo(1).present_position        # physical position, device units
        sim.servo(1).push_by_hand(1500, speed=800)   # felt only while torque is off
        sim.trigger("overload", 1)           # or unplug / replug / overheat / brownout
        sim.trace_rows()                     # [(time_s, servo, command, value), ...]

Kinds, ids and models:
- `dynamixel`: ids 0-252; models XL330-M288-T, XL430-W250-T, XM430-W350-T, XM430-W210-T (Protocol
  2.0) and AX-12A (Protocol 1.0); control tables are data in `control_tables.py`. Units: ticks.
- `feetech`: ids 0-253; models STS3215, STS3032, STS3250 (protocol sts: little-endian, SYNC_READ)
  and SCS0009 (protocol scs: big-endian); control tables are data in `feetech/tables.py`. Units:
  steps.
- `maestro`: a Mini Maestro 24, channels 0-23, device number 12. Units: quarter-microseconds.
- `ssc32`: channels 0-31. Units: microseconds.
  Hobby servo models: `hobby` (0.12 s/60 deg, 5 us deadband), `hobby-fast` (0.06 s/60 deg), SG90,
  MG90S, MG996R;
  `maestro-channel` / `ssc32-channel` mean `hobby`. They report nothing: Get Position / QP give
  the controller's ramped pulse, `present_position` (and trace `present` rows) the horn.

Timing: the pty moves bytes instantly, so the simulator keeps a virtual wire at the configured
baud (10 bits a byte): replies arrive when their last byte would, after the return delay, one
after another for broadcasts; a client writing faster than the wire sees its replies queue up
behind the backlog, as behind a real adapter's buffer. Byte-level details of each firmware are
in the module docstrings: `dynamixel/servo.py` (control-table rules), `dynamixel/protocol2.py`,
`dynamixel/protocol1.py`, `feetech/servo.py` and `feetech/bus.py`, `maestro.py`, `ssc32.py` (their common base: `controller.py`); physics in `physics.py` and `hobby.py`;
faults in `faults.py`; scenario files in `scenario.py`; the trace in `trace.py`.

The PCA9685 PWM board is an I2C device, which no pseudo-terminal can stand in for: its register
model (`pca9685.py`) runs in the client's process behind an SMBus-shaped transport, with the same
hobby-servo physics, trace and faults (`pca9685_bus.py`, `start_pca9685_sim`).

Not simulated: Dynamixel operating modes other than position (the servo holds position), Drive
Mode reverse, indirect addresses, Maestro scripts and per-channel settings other than the default
range, SSC-32 discrete outputs and analog inputs. Instructions take effect when the simulator reads
them, not when their last byte would have crossed the wire: only replies wait for the wire, so a
client flooding the line faster than its baud (bench_sim's ceiling test) sees writes applied
sooner than a real bus could carry them; a client that waits for replies or streams below the
line rate (100 Hz of 6 goals is 4 % of 1 Mbaud) sees no difference.

The device side of every protocol is implemented here from the protocol documents; nothing in this
package imports dynamixel_sdk.
"""

from firmware_sim.faults import FaultSpec, parse_faults
from firmware_sim.servo import SimServo, SimServoSpec
from firmware_sim.simulator import Simulator, start_sim

__all__ = ["FaultSpec", "SimServo", "SimServoSpec", "Simulator", "parse_faults", "start_sim"]
