"""benchmarks/bench_stream.py reports, in one run, a no-work baseline beside each streamed rate and
the machine's load at its start and end, so its table in docs/performance.md is a ratio a reader can reproduce.
(No timing is asserted: speed is the benchmark's to report, not a test's to judge.)"""

from __future__ import annotations

from benchmark_modules import load_benchmark


def test_each_rate_has_its_baseline_and_the_load_is_stated() -> None:
    bench = load_benchmark("bench_stream")
    run = bench.measure_stream(0.2, rates=(50.0, 100.0))
    assert [r["rate"] for r in run["rows"]] == [50.0, 100.0]
    for row in run["rows"]:
        base = row["baseline"]
        assert base["rate"] == row["rate"]
        # the same number of frames on the same clock, the baseline sending nothing
        assert base["sent"] + base["skipped"] == row["total"] == int(0.2 * row["rate"]) + 1
        assert row["sent"] + row["skipped"] == row["total"]
        assert base["p99"] >= 0 and row["p99"] >= 0
    assert run["load_start"] >= 0 and run["load_end"] >= 0 and run["cores"] >= 1
