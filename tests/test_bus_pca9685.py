"""The PCA9685 driver's bytes against the register facts (docs/hardware.md#pca9685), on the
simulated board's SMBus-shaped transport: the frequency sequence, one auto-increment write per
frame, full OFF, read-back, and a board that restarts or vanishes. The register model itself
(firmware_sim/pca9685.py) is checked byte by byte too, since the driver's tests stand on it."""

from __future__ import annotations

import time
from pathlib import Path

import pytest
from smbus2 import i2c_msg

from animatronic.bus.base import BusFault
from animatronic.bus.pca9685 import Pca9685Bus, frame_messages, prescale_for
from animatronic.errors import ConfigError
from firmware_sim import SimServoSpec
from firmware_sim.pca9685 import Pca9685Chip
from firmware_sim.pca9685_bus import SimI2CBus, start_pca9685_sim


class Recording(SimI2CBus):
    """The simulator's transport, logging every transaction as (time, [(kind, bytes or n)])."""

    def __init__(self, sim) -> None:
        super().__init__(sim)
        self.log: list[tuple[float, list[tuple[str, object]]]] = []

    def _transfer(self, messages):
        self.log.append((time.monotonic(), [("r" if is_read else "w", payload) for _, is_read, payload in messages]))
        return super()._transfer(messages)

    def writes(self) -> list[bytes]:
        """Every single-message write (register, value...) in order."""
        return [bytes(m[0][1]) for _, m in self.log if len(m) == 1 and m[0][0] == "w"]


def board(n: int = 4, **kwargs):
    return start_pca9685_sim([SimServoSpec(id=c, model="hobby", position=1500) for c in range(n)], **kwargs)


def test_prescale_is_the_datasheet_formula():
    # round(25 MHz / (4096 f)) - 1: 121 at 50 Hz, 101 at 60 Hz, 60 at 100 Hz; a 27 MHz clock: 131.
    assert [prescale_for(f) for f in (50, 60, 100)] == [121, 101, 60]
    assert prescale_for(50, 27_000_000) == 131
    with pytest.raises(ConfigError, match="outside what a PCA9685"):
        prescale_for(2000)


def test_the_frequency_sequence_sleeps_sets_prescale_wakes_waits_and_restarts():
    with board() as sim:
        t = Recording(sim)
        Pca9685Bus(t, port_name="sim")
        # Read MODE1 (power-on 0x11), sleep with RESTART masked, PRE_SCALE 121, MODE2 OUTDRV
        # (OCH 0: outputs change on STOP), wake with AI, then RESTART + AI.
        assert t.log[0][1] == [("w", bytes([0x00])), ("r", 1)]
        assert t.writes() == [bytes([0x00, 0x11]), bytes([0xFE, 121]), bytes([0x01, 0x04]),
                              bytes([0x00, 0x21]), bytes([0x00, 0xA1])]
        wake, restart = t.log[-2][0], t.log[-1][0]
        assert restart - wake >= 500e-6                 # the oscillator's 500 µs
        assert sim.chip.prescale == 121 and sim.chip.regs[0x00] == 0x21 and sim.chip.early_restarts == 0


def test_a_board_already_running_at_the_rate_is_left_alone():
    with board() as sim:
        first = Pca9685Bus(sim.transport, port_name="sim")
        first.write_goals({0: 1600})
        t = Recording(sim)
        Pca9685Bus(t, port_name="sim")                  # a second run: the pose stays held
        assert t.writes() == []
        assert first.read_positions([0]) == {0: round(328 * 4.88)}


def test_one_frame_is_one_auto_increment_write_of_every_channel():
    with board(16) as sim:
        t = Recording(sim)
        bus = Pca9685Bus(t, port_name="sim")
        t.log.clear()
        bus.write_goals({0: 1500, 1: 1600, 2: 1700, 3: 1800})
        (_, msgs), = t.log
        # 1500 µs / 4.88 µs per count = 307 = 0x133: ON 0, OFF 0x133, low byte first.
        assert msgs == [("w", bytes([0x06, 0, 0, 0x33, 0x01, 0, 0, 0x48, 0x01, 0, 0, 0x5C, 0x01, 0, 0, 0x71, 0x01]))]
        t.log.clear()
        bus.write_goals({ch: 1500 for ch in range(16)})
        (_, msgs), = t.log
        assert len(msgs) == 1 and len(msgs[0][1]) == 65 and msgs[0][1][0] == 0x06   # over 32: i2c_rdwr
        assert bus.read_positions(range(16)) == {ch: 1498 for ch in range(16)}


def test_channels_with_a_gap_are_one_transaction_of_one_message_per_run():
    msgs = frame_messages(0x40, {0: (0, 307), 1: (0, 307), 5: (0, 400)})
    assert [list(m) for m in msgs] == [[0x06, 0, 0, 0x33, 1, 0, 0, 0x33, 1], [0x1A, 0, 0, 0x90, 1]]
    assert all(m.addr == 0x40 for m in msgs)


def test_smbus_block_writes_would_stop_at_eight_channels():
    with board() as sim:
        with pytest.raises(ValueError):
            sim.transport.write_i2c_block_data(0x40, 0x06, [0] * 36)


def test_torque_off_is_full_off_and_the_servo_goes_limp():
    with board() as sim:
        t = Recording(sim)
        bus = Pca9685Bus(t, port_name="sim")
        bus.write_goals({0: 1500, 1: 1500})
        time.sleep(0.05)
        assert sim.servo(1).torque_enabled
        t.log.clear()
        bus.set_torque([1], False)
        assert t.log[0][1] == [("w", bytes([0x0A, 0, 0, 0, 0x10]))]   # LED1: full OFF bit
        time.sleep(0.05)
        assert not sim.servo(1).torque_enabled and sim.servo(0).torque_enabled
        assert bus.read_positions([0, 1]) == {0: 1498, 1: 0}
        bus.set_torque([1], True)                                     # the last pulse again
        assert bus.read_positions([1]) == {1: 1498}


def test_pulses_reach_the_servo_at_the_next_pwm_period():
    with board(1) as sim:
        bus = Pca9685Bus(sim.transport, port_name="sim")
        bus.write_goals({0: 1500})
        time.sleep(0.05)
        with sim.lock:
            before = sim.now()
            bus.write_goals({0: 2000})
            out = sim.chip.outputs[0]
            edge = sim.chip.next_period_start(before)
            assert out.pulse_at(edge - 1e-6) == pytest.approx(307 * 4.88)
            assert out.pulse_at(edge + 1e-6) == pytest.approx(410 * 4.88)
            assert 0 < edge - before <= sim.chip.period_s
        assert sim.chip.period_s == pytest.approx(4096 * 122 / 25e6)      # 19.99 ms: 50.03 Hz


@pytest.mark.parametrize("osc, told, expect", [(26_500_000, None, 1500 * 25 / 26.5), (26_500_000, 26_500_000, 1500)])
def test_an_oscillator_off_nominal_skews_pulses_unless_the_driver_is_told(osc, told, expect):
    with board(1, oscillator_hz=osc) as sim:
        bus = Pca9685Bus(sim.transport, port_name="sim", **({"oscillator_hz": told} if told else {}))
        bus.write_goals({0: 1500})
        assert sim.chip.outputs[0].commanded == pytest.approx(expect, abs=3)


def test_a_board_that_vanishes_is_a_bus_fault_and_the_shutdown_steps_do_not_raise():
    with board() as sim:
        bus = Pca9685Bus(sim.transport, port_name="sim")
        bus.prepare_streaming([0, 1], 50.0)
        bus.write_goals({0: 1500, 1: 1500})
        sim.trigger("unplug", 0x40)
        time.sleep(0.05)
        with pytest.raises(BusFault, match=r"^bus sim \(PCA9685 at 0x40\): input/output failed: Remote I/O error"):
            bus.write_goals({0: 1500})
        assert bus.ping([0, 1]) == {0: None, 1: None}
        assert bus.read_positions([0]) == {0: None}
        bus.recover()
        assert not sim.servo(0).torque_enabled          # unpowered: no pulses, the servos limp
        bus.close()


def test_a_brownout_is_seen_within_a_telemetry_period_and_recover_sets_the_board_up_again():
    with board() as sim:
        bus = Pca9685Bus(sim.transport, port_name="sim")
        bus.prepare_streaming([0, 1], 50.0)
        bus.write_goals({0: 1600, 1: 1600})
        for frame in range(5):
            assert bus.service(frame) is None
        sim.brownout()
        with pytest.raises(BusFault, match=r"the board restarted \(MODE1 0x11: asleep") as err:
            for frame in range(5, 10):
                bus.write_goals({0: 1600, 1: 1600})
                bus.service(frame)
        assert err.value.kind == "reset"
        assert bus.read_positions([0, 1]) == {0: 0, 1: 0}  # nothing generated since the reset
        bus.recover()
        assert sim.chip.prescale == 121
        bus.write_goals({0: 1600, 1: 1600})
        assert bus.read_positions([0, 1]) == {0: 1601, 1: 1601}


def test_a_noisy_bus_is_ridden_out_by_trying_again():
    with board(faults="seed=4,drop=0.1") as sim:
        bus = Pca9685Bus(sim.transport, port_name="sim")
        for _ in range(50):
            bus.write_goals({0: 1500, 1: 1700})
        assert bus.counters["retried_transfers"] > 0 and sim.failed_transfers > 0
        assert bus.read_positions([1]) == {1: 1698}


# ---- the register model ------------------------------------------------------------------------

def test_power_on_state_is_asleep_with_every_output_off():
    chip = Pca9685Chip()
    chip.write(bytes([0x00]), 0.0)
    assert chip.read(2, 0.0) == bytes([0x11, 0x11])          # no AI: the pointer stays on MODE1
    chip.write(bytes([0x01]), 0.0)
    assert chip.read(1, 0.0) == bytes([0x04]) and chip.prescale == 0x1E
    assert all(chip.channel_pulse(ch) is None for ch in range(16))


def test_prescale_is_taken_only_asleep():
    chip = Pca9685Chip()
    chip.write(bytes([0xFE, 121]), 0.0)
    assert chip.prescale == 121                              # asleep at power-on
    chip.write(bytes([0x00, 0x20]), 0.0)                     # wake
    chip.write(bytes([0xFE, 60]), 0.001)
    assert chip.prescale == 121 and chip.ignored_prescale_writes == 1


def test_without_auto_increment_every_byte_lands_in_one_register():
    chip = Pca9685Chip()
    chip.write(bytes([0x06, 1, 2, 3, 4]), 0.0)
    assert list(chip.regs[0x06:0x0A]) == [4, 0x10, 0, 0x10]
    chip.write(bytes([0x00, 0x31]), 0.0)                     # AI (still asleep)
    chip.write(bytes([0x06, 0, 0, 0x33, 0x01]), 0.0)
    assert list(chip.regs[0x06:0x0A]) == [0, 0, 0x33, 0x01]


def test_full_off_wins_over_full_on_and_the_all_led_registers_write_every_channel():
    chip = Pca9685Chip()
    chip.write(bytes([0x00, 0x31]), 0.0)
    chip.write(bytes([0xFA, 0, 0x10, 0, 0x10]), 0.0)          # ALL_LED: full ON and full OFF
    assert all(chip.channel_pulse(ch) is None for ch in range(16))
    chip.write(bytes([0xFA, 0, 0, 0x33, 0x01]), 0.0)
    assert [chip.channel_pulse(ch) for ch in range(16)] == [pytest.approx(307 * (0x1E + 1) / 25)] * 16
    chip.write(bytes([0xFA]), 0.0)
    assert chip.read(4, 0.0) == bytes(4)                      # write-only


def test_sleep_with_outputs_running_sets_restart_and_they_wait_for_it():
    chip = Pca9685Chip()
    chip.write(bytes([0x00, 0x21]), 0.0)                      # wake, AI
    chip.write(bytes([0x06, 0, 0, 0x33, 0x01]), 0.001)
    chip.stop(0.001)
    t = chip.next_period_start(0.001)
    assert chip.outputs[0].pulse_at(t + 1e-6) is not None
    chip.write(bytes([0x00, 0x31]), 0.1)                      # to sleep: RESTART set
    chip.write(bytes([0x00]), 0.1)
    assert chip.read(1, 0.1)[0] & 0x80
    chip.write(bytes([0x00, 0x21]), 0.2)                      # awake, not restarted: still off
    assert chip.outputs[0].pulse_at(0.25) is None
    chip.write(bytes([0x00, 0xA1]), 0.2002)                   # RESTART within 500 µs: ignored
    assert chip.early_restarts == 1 and chip.outputs[0].pulse_at(0.25) is None
    chip.write(bytes([0x00, 0xA1]), 0.201)
    assert chip.outputs[0].pulse_at(0.25) == pytest.approx(307 * (0x1E + 1) / 25)   # prescale 30: 1.24 µs


# ---- opening the real /dev/i2c-N through smbus2 ------------------------------------------------

def test_a_missing_i2c_bus_says_how_to_enable_one(tmp_path, capsys):
    from animatronic.cli import main
    robot = tmp_path / "head.yaml"
    from animatronic.paths import shipped
    robot.write_text(shipped("robots", "pca9685-head.yaml").read_text().replace("i2c_bus: 1 ", "i2c_bus: 97 "))
    assert main(["check", str(robot), "--port", "i2c"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: bus.i2c_bus: /dev/i2c-97 does not exist: enable I2C") and err.count("\n") == 1


def test_a_port_that_is_no_i2c_bus_is_refused_by_smbus2():
    from animatronic.bus.pca9685 import open_i2c
    from animatronic.errors import BusError
    with pytest.raises(BusError, match=r"cannot open /dev/null: .* \(not an I2C bus\?\)"):
        open_i2c("/dev/null")          # smbus2's I2C_FUNCS ioctl fails on anything but i2c-dev


def test_a_port_typed_on_the_command_line_is_named_as_such(tmp_path, capsys):
    from animatronic.cli import main
    from animatronic.paths import shipped
    assert main(["check", str(shipped("robots", "pca9685-head.yaml")), "--port", "/dev/i2c-97"]) == 2
    assert capsys.readouterr().err.startswith("error: --port: /dev/i2c-97 does not exist: enable I2C")


def test_reads_are_one_per_transfer_and_last_as_the_raspberry_pi_controller_takes_them():
    with board() as sim:
        t = Recording(sim)
        bus = Pca9685Bus(t, port_name="sim")
        bus.write_goals({0: 1500, 2: 1700})
        t.log.clear()
        assert bus.read_positions([0, 2]) == {0: 1498, 2: 1698}
        # MODE1 (write its address, read 1), then LED0..LED2 in one auto-increment read of 12.
        assert [m for _, m in t.log] == [[("w", bytes([0x00])), ("r", 1)], [("w", bytes([0x06])), ("r", 12)]]
        mode, leds = i2c_msg.read(0x40, 1), i2c_msg.read(0x40, 4)
        with pytest.raises(OSError) as err:        # a read before the last message: refused
            sim.transport.i2c_rdwr(i2c_msg.write(0x40, [0]), mode, i2c_msg.write(0x40, [6]), leds)
        assert err.value.errno == 95               # EOPNOTSUPP


HEAD = str(Path(__file__).resolve().parents[1] / "config" / "robots" / "pca9685-head.yaml")


@pytest.mark.parametrize("args", [["sim", "pca9685"], ["sim", "--robot", HEAD]])
def test_the_pty_simulator_says_in_one_line_that_it_has_no_pca9685(args, capsys):
    import os

    from animatronic.cli import main
    fds = len(os.listdir("/proc/self/fd"))
    assert main(args) == 2
    out = capsys.readouterr()
    assert out.out == "" and out.err.count("\n") == 1
    assert out.err.startswith("error: sim: a PCA9685 is an I2C board, and no pseudo-terminal can stand in")
    assert len(os.listdir("/proc/self/fd")) == fds           # the pseudo-terminal it opened is closed
