"""Benchmark of the simulated servo bus, driven by the real dynamixel-sdk over the pty.

    python benchmarks/bench_sim.py [--n 300] [--seconds 2] [--in-process]

Prints (1) the round-trip time per instruction (median, p95, worst; failed = SDK timeouts) against the physical minimum at 1 Mbaud (the
instruction's and reply's wire time plus the return delay, here set to 0), and (2) the highest
sync-write rate the simulator sustains for 6 servos, against the bus's physical limit
(docs/hardware.md: a 44-byte sync write of 6 goal positions takes 0.44 ms at 1 Mbaud).

By default the simulator runs as `animatronic sim` in its own process, as a user would run it,
so the client's busy-polling does not compete with it for the GIL; `--in-process` measures the
`start_sim` API that tests and `--port sim` use.
"""

from __future__ import annotations

import argparse
import os
import select
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import time

import dynamixel_sdk as sdk

BAUD = 1_000_000
IDS = (1, 2, 3, 4, 5, 6)
BYTE_S = 10 / BAUD


def wire_ms(*byte_counts: int) -> float:
    return sum(byte_counts) * BYTE_S * 1000


def start_simulator(in_process: bool, trace_path: str):
    ids = ",".join(map(str, IDS))
    if in_process:
        from firmware_sim import SimServoSpec, start_sim
        sim = start_sim("dynamixel", [SimServoSpec(id=i) for i in IDS], baud=BAUD, trace_path=trace_path)
        return sim.port, sim.stop
    proc = subprocess.Popen([sys.executable, "-m", "animatronic", "sim", "dynamixel", "--ids", ids,
                             "--baud", str(BAUD), "--trace", trace_path], stdout=subprocess.PIPE, text=True)
    ready, _, _ = select.select([proc.stdout], [], [], 30)
    if not ready:
        raise SystemExit("the simulator did not start")
    port = proc.stdout.readline().split("port:", 1)[1].strip()

    def stop() -> None:
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=10)
    return port, stop


class _Capture:
    """Stands in for a PortHandler so the SDK builds a packet without sending it."""

    is_using = False

    def __init__(self) -> None:
        self.sent = b""

    def clearPort(self) -> None: ...

    def writePort(self, packet) -> int:
        self.sent = bytes(packet)
        return len(packet)


def sdk_bytes(ph, ids, goal: int) -> bytes:
    """The bytes GroupSyncWrite sends for `goal` on every id (built by the SDK itself)."""
    cap = _Capture()
    param = []
    for i in ids:
        param += [i] + list(goal.to_bytes(4, "little"))
    ph.syncWriteTxOnly(cap, 116, 4, param, len(param))
    return cap.sent


def timed(fn, n: int) -> list[float]:
    out = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        out.append((time.perf_counter() - t0) * 1000)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=300, help="transactions per instruction")
    ap.add_argument("--seconds", type=float, default=2.0, help="length of the sync-write burst")
    ap.add_argument("--raw", type=int, default=5000, help="pre-built sync writes for the ceiling test")
    ap.add_argument("--in-process", action="store_true")
    args = ap.parse_args()
    sdk.port_handler.LATENCY_TIMER = 16
    workdir = tempfile.mkdtemp(prefix="bench_sim.")
    trace_path = os.path.join(workdir, "trace.csv")
    port_name, stop = start_simulator(args.in_process, trace_path)
    stopped = False
    try:
        port = sdk.PortHandler(port_name)
        assert port.openPort() and port.setBaudRate(BAUD)
        ph = sdk.PacketHandler(2.0)
        for i in IDS:
            assert ph.write1ByteTxRx(port, i, 9, 0) == (0, 0)        # Return Delay Time 0, for streaming
            assert ph.write1ByteTxRx(port, i, 64, 1) == (0, 0)

        failures: list[int] = []

        def check(result) -> None:
            code = result if isinstance(result, int) else result[-2] if len(result) == 3 else result[0]
            if code != sdk.COMM_SUCCESS:
                failures.append(code)      # a timeout on a loaded machine: counted, not fatal

        reader = sdk.GroupSyncRead(port, ph, 132, 4)
        bulk = sdk.GroupBulkRead(port, ph)
        for i in IDS:
            reader.addParam(i)
            bulk.addParam(i, 132, 4)
        writer = sdk.GroupSyncWrite(port, ph, 116, 4)
        for i in IDS:
            writer.addParam(i, list((2048).to_bytes(4, "little")))

        # (name, callable, physical minimum in ms: instruction + replies on the wire)
        cases = [
            ("PING", lambda: check(ph.ping(port, 1)), wire_ms(10, 14)),
            ("READ 4 B", lambda: check(ph.read4ByteTxRx(port, 1, 132)), wire_ms(14, 15)),
            ("WRITE 4 B", lambda: check(ph.write4ByteTxRx(port, 1, 116, 2048)), wire_ms(16, 11)),
            ("REG_WRITE", lambda: check(ph.regWriteTxRx(port, 1, 116, 4, [0, 8, 0, 0])), wire_ms(16, 11)),
            ("SYNC_READ x6", lambda: check(reader.txRxPacket()), wire_ms(14 + 6, 6 * 15)),
            ("BULK_READ x6", lambda: check(bulk.txRxPacket()), wire_ms(10 + 30, 6 * 15)),
        ]
        timed(lambda: check(ph.ping(port, 1)), 50)          # warm up both processes
        mode = "in-process start_sim" if args.in_process else "animatronic sim (own process)"
        print(f"simulated Dynamixel bus, 6 x XL330-M288-T, {BAUD} baud, return delay 0; {mode}; n={args.n}")
        print(f"{'instruction':<26}{'median ms':>10}{'p95 ms':>9}{'max ms':>9}{'wire ms':>9}{'ratio':>8}{'failed':>8}")
        for name, fn, minimum in cases:
            failures.clear()
            times = sorted(timed(fn, args.n))
            median, p95 = statistics.median(times), times[int(0.95 * (len(times) - 1))]
            print(f"{name:<26}{median:>10.3f}{p95:>9.3f}{times[-1]:>9.3f}{minimum:>9.3f}{median / minimum:>8.1f}"
                  f"{len(failures):>8}")

        # Highest sustained sync-write rate: the client writes back-to-back (faster than any wire),
        # the simulator's trace stamps every goal it applied with its own clock.
        goals = [2048 + (k % 400) for k in range(1_000_000)]
        sent, t0 = 0, time.perf_counter()
        while time.perf_counter() - t0 < args.seconds:
            for i in IDS:
                writer.changeParam(i, list(goals[sent].to_bytes(4, "little")))
            writer.txPacket()
            sent += 1
        client_rate = sent / (time.perf_counter() - t0)
        # The simulated line is now backed up by sent x 0.44 ms, as a real adapter's buffer would be:
        # replies wait until it has drained.
        time.sleep(sent * wire_ms(44) / 1000 + 0.2)
        last = ph.read4ByteTxRx(port, 6, 116)
        # The simulator's own ceiling: the same SDK-built packets, pre-built and written in blocks, so
        # the Python client is not the bottleneck.
        raw = [sdk_bytes(ph, IDS, 1000 + k % 2000) for k in range(args.raw)]
        for k in range(0, len(raw), 100):
            port.writePort(b"".join(raw[k:k + 100]))
        time.sleep(args.raw * wire_ms(44) / 1000 + 0.5)
        port.closePort()
        stop()
        stopped = True
        with open(trace_path) as f:
            stamps = [float(line.split(",")[0]) for line in f if ",6,goal," in line]
        burst = stamps[-(sent + args.raw):-args.raw]
        sim_rate = (len(burst) - 1) / (burst[-1] - burst[0])
        blasted = stamps[-args.raw:]
        ceiling = (len(blasted) - 1) / (blasted[-1] - blasted[0])
        physical = 1 / (44 * BYTE_S)
        print(f"sync write x6, SDK client: sent {sent} in {args.seconds:g} s ({client_rate:.0f} Hz); the simulator applied "
              f"all {len(burst)} at {sim_rate:.0f} Hz (last goal {'applied' if last[0] == goals[sent - 1] else 'NOT applied'})")
        print(f"sync write x6, pre-built packets: the simulator applied {len(blasted)} of {args.raw} at {ceiling:.0f} Hz "
              f"(its ceiling)")
        print(f"physical limit at 1 Mbaud (44 B x 10 bit): {physical:.0f} Hz -> simulator ceiling / wire = "
              f"{ceiling / physical:.1f}; a 100 Hz stream needs {100 / physical * 100:.1f} % of the wire")
    finally:
        if not stopped:
            stop()
        shutil.rmtree(workdir, ignore_errors=True)


if __name__ == "__main__":
    main()
