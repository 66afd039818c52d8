

def test_the_command_line_runs_one_blas_thread_unless_told_otherwise():
    # OpenBLAS's idle threads spin on the other core (docs/performance.md "Speed"); the variable
    # must be set before numpy loads, so in a new interpreter, as the console script starts
    import subprocess
    import sys
    code = "import animatronic.cli, os; print(os.environ['OPENBLAS_NUM_THREADS'])"
    env = {k: v for k, v in __import__("os").environ.items() if k != "OPENBLAS_NUM_THREADS"}
    assert subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True).stdout.strip() == "1"
    env["OPENBLAS_NUM_THREADS"] = "2"
    assert subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True).stdout.strip() == "2"
