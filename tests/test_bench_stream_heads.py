"""benchmarks/bench_stream_heads.py streams to each head it is given beside the loop that sends
nothing, in one run, and says the machine's load: a ratio a reader can reproduce. (No timing is
asserted: speed is the benchmark's to report.)"""

from __future__ import annotations

import re
import sys

from benchmark_modules import load_benchmark


def test_every_head_and_the_baseline_get_the_same_frames(capsys) -> None:
    module = load_benchmark("bench_stream_heads")
    try:
        assert module.main(["--heads", "dynamixel,feetech", "--seconds", "0.2", "--repeat", "1"]) == 0
    finally:
        sys.modules.pop("bench_stream", None)
    out = capsys.readouterr().out
    rows = {line.split("|")[1].strip(): line.split("|")[2].strip() for line in out.splitlines()
            if line.startswith("| ") and not line.startswith("| head")}
    assert rows == {"dynamixel": "21", "feetech": "21", "baseline": "21"}     # 0.2 s at 100 Hz, + 1
    assert re.search(r"load average \(1 min\) [\d.]+ at the start, [\d.]+ at the end, on \d+ cores", out)
