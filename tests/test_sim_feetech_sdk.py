"""The real `feetech-servo-sdk` (module scservo_sdk, as LeRobot uses it) against the simulated
Feetech servos, for both families: what the SDK puts on the wire is the document's bytes, and
what the simulator answers is what the SDK understands (docs/hardware.md, "Feetech bus servos").

The SDK keeps its byte order in one process-wide switch (`PacketHandler(end)` sets it), so each
test here sets it for its own family and puts it back.
"""

from __future__ import annotations

import time

import pytest

scs = pytest.importorskip("scservo_sdk")
from scservo_sdk import scservo_def  # noqa: E402

from firmware_sim import SimServoSpec, start_sim  # noqa: E402

FAMILIES = {"sts": ("STS3215", 0, 777, 2048), "scs": ("SCS0009", 1, 1284, 512)}


@pytest.fixture(params=sorted(FAMILIES))
def bus(request, monkeypatch):
    model, end, number, centre = FAMILIES[request.param]
    # The simulator answers from a thread of this process: on a loaded machine a reply can come
    # after the SDK's 16 ms timer (a -6, COMM_RX_TIMEOUT, in CI), which is scheduling, not the
    # protocol these tests check; as the separate-process test below does, allow 40 ms.
    monkeypatch.setattr(scs.port_handler, "LATENCY_TIMER", 40)
    saved = scservo_def.SCS_END
    sent: list[bytes] = []
    with start_sim("feetech", [SimServoSpec(id=i, model=model, position=centre) for i in (1, 2, 3)]) as sim:
        port = scs.PortHandler(sim.port)
        assert port.openPort()
        real_write = port.writePort

        def write(packet):                      # what the SDK puts on the wire
            sent.append(bytes(packet))
            return real_write(packet)
        port.writePort = write
        ph = scs.PacketHandler(end)
        try:
            yield request.param, sim, port, ph, number, sent
        finally:
            port.closePort()
            scservo_def.SCS_END = saved


def test_ping_is_two_transactions_and_reads_the_model_number(bus):
    family, sim, port, ph, number, sent = bus
    model, result, error = ph.ping(port, 2)
    assert (model, result, error) == (number, scs.COMM_SUCCESS, 0)
    assert sent == [bytes.fromhex("ffff020201fa"), bytes.fromhex("ffff0204020302f2")]
    assert ph.ping(port, 9)[1] == scs.COMM_RX_TIMEOUT


def test_write_read_and_the_byte_order_of_each_family(bus):
    family, sim, port, ph, number, sent = bus
    assert ph.write1ByteTxRx(port, 1, 40, 1) == (scs.COMM_SUCCESS, 0)
    target = 2000 if family == "sts" else 700
    assert ph.write2ByteTxRx(port, 1, 42, target) == (scs.COMM_SUCCESS, 0)
    lo, hi = target & 0xFF, target >> 8
    assert sent[-1][5:8] == (bytes([42, lo, hi]) if family == "sts" else bytes([42, hi, lo]))
    assert sim.servo(1).goal_position == target
    time.sleep(0.4)
    value, result, _ = ph.read2ByteTxRx(port, 1, 56)
    assert result == scs.COMM_SUCCESS and value == sim.servo(1).present_position == target


def test_sync_write_moves_every_servo_in_one_packet(bus):
    family, sim, port, ph, number, sent = bus
    for i in (1, 2, 3):
        ph.write1ByteTxRx(port, i, 40, 1)
    goals = {1: 400, 2: 450, 3: 500} if family == "scs" else {1: 1800, 2: 2100, 3: 2300}
    group = scs.GroupSyncWrite(port, ph, 42, 2)
    for i, g in goals.items():
        group.addParam(i, [scs.SCS_LOBYTE(g), scs.SCS_HIBYTE(g)])
    n = len(sent)
    assert group.txPacket() == scs.COMM_SUCCESS
    assert len(sent) == n + 1 and sent[-1][2] == 0xFE and sent[-1][4] == 0x83
    time.sleep(0.5)
    assert {i: sim.servo(i).present_position for i in goals} == goals


def test_sync_read_on_sts_and_none_on_scs(bus):
    family, sim, port, ph, number, sent = bus
    group = scs.GroupSyncRead(port, ph, 56, 2)
    for i in (1, 2, 3):
        group.addParam(i)
    result = group.txRxPacket()
    if family == "scs":
        assert result == scs.COMM_RX_TIMEOUT          # SCS firmware has no SYNC_READ
        return
    assert result == scs.COMM_SUCCESS
    assert [group.getData(i, 56, 2) for i in (1, 2, 3)] == [2048, 2048, 2048]
    assert sent[-1] == bytes.fromhex("fffffe0782380201020338")


def test_reg_write_then_action(bus):
    family, sim, port, ph, number, sent = bus
    ph.write1ByteTxRx(port, 3, 40, 1)
    target = 2200 if family == "sts" else 600
    assert ph.regWriteTxRx(port, 3, 42, 2, [scs.SCS_LOBYTE(target), scs.SCS_HIBYTE(target)]) == \
        (scs.COMM_SUCCESS, 0)
    assert sim.servo(3).goal_position != target
    assert ph.action(port, 3) == scs.COMM_SUCCESS
    assert sim.servo(3).goal_position == target


def test_the_status_byte_s_error_bits_reach_the_sdk(bus):
    family, sim, port, ph, number, sent = bus
    ph.write1ByteTxRx(port, 2, 40, 1)
    sim.servo(2).raise_hardware_error("overload")
    _, result, error = ph.read1ByteTxRx(port, 2, 40)
    assert result == scs.COMM_SUCCESS and error == 0x20
    assert "Overload" in ph.getRxPacketError(error)


def test_sign_magnitude_goal_velocity_as_the_sdk_encodes_it():
    with start_sim("feetech", [SimServoSpec(id=1, model="STS3215")]) as sim:
        saved = scservo_def.SCS_END
        port = scs.PortHandler(sim.port)
        try:
            assert port.openPort()
            ph = scs.PacketHandler(0)
            assert ph.write2ByteTxRx(port, 1, 46, scs.SCS_TOSCS(-300, 15))[0] == scs.COMM_SUCCESS
            assert sim.servo(1).get("Goal_Velocity") == -300
            raw, _, _ = ph.read2ByteTxRx(port, 1, 46)
            assert raw == 0x8000 | 300 and scs.SCS_TOHOST(raw, 15) == -300
        finally:
            port.closePort()
            scservo_def.SCS_END = saved


@pytest.mark.parametrize("protocol, model, end, number", [("sts", "STS3250", 0, 2825), ("scs", "SCS0009", 1, 1284)])
def test_the_sim_command_serves_the_real_sdk_from_another_process(tmp_path, monkeypatch, protocol, model,
                                                                  end, number):
    """`animatronic sim feetech` as users run it: one `port:` line, the SDK's ping and a goal
    answered by a separate process, exit 0 on SIGTERM with the trace written."""
    import csv
    import select
    import signal
    import subprocess
    import sys
    # The simulator runs in its own process on a shared machine: give each reply the time a
    # starved process may need (the SDK's own 16 ms timer would count scheduling stalls as loss).
    monkeypatch.setattr(scs.port_handler, "LATENCY_TIMER", 40)
    trace = tmp_path / "trace.csv"
    proc = subprocess.Popen([sys.executable, "-m", "animatronic", "sim", "feetech", "--protocol", protocol,
                             "--ids", "1,4", "--model", model, "--trace", str(trace)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    saved = scservo_def.SCS_END
    try:
        ready, _, _ = select.select([proc.stdout], [], [], 30)
        assert ready, "no port line"
        line = proc.stdout.readline()
        assert line.startswith("port: /dev/pts/"), line
        port = scs.PortHandler(line[len("port: "):].strip())
        assert port.openPort()
        ph = scs.PacketHandler(end)
        assert ph.ping(port, 1) == (number, scs.COMM_SUCCESS, 0)
        assert ph.ping(port, 4) == (number, scs.COMM_SUCCESS, 0)
        assert ph.write2ByteTxRx(port, 4, 42, 600) == (scs.COMM_SUCCESS, 0)
        port.closePort()
    finally:
        scservo_def.SCS_END = saved
        proc.send_signal(signal.SIGTERM)
        out, err = proc.communicate(timeout=30)
    assert proc.returncode == 0, err
    with open(trace, newline="") as f:
        rows = list(csv.DictReader(f))
    assert [(r["servo"], r["command"]) for r in rows if r["command"] == "ping"] == [("1", "ping"), ("4", "ping")]
    assert [(r["servo"], r["value"]) for r in rows if r["command"] == "goal"] == [("4", "600")]
