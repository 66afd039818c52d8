"""What a new user tripped over, trying the commands in a fresh clone: each one fixed, each checked
here as the user met it (the command line, its exit status, its one `error:` line)."""

from __future__ import annotations

import os
import re
import socket
import subprocess
import sys
from pathlib import Path

import pytest

from animatronic.cli import COMMANDS, build_parser
from animatronic.errors import ConfigError
from preview_support import cli, error_line

ROOT = Path(__file__).resolve().parents[1]
PAPA = ROOT / "docs" / "papa.segs"


def declared(command: str) -> dict[str, str]:
    """flag -> help text of every option `animatronic COMMAND` declares."""
    parser = build_parser(command)
    sub = next(a for a in parser._actions if a.dest == "command")
    return {flag: action.help for action in sub.choices[command]._actions for flag in action.option_strings}


def test_an_input_takes_the_same_options_on_every_command_that_takes_it():
    """TEXT (say, preview), TIMINGS (plan, stream, preview), FAP and trajectory files (stream):
    each option of the input is declared, with the same help, by every command taking it."""
    from animatronic.resolver import BY_NAME
    takers = {"text": ("say", "preview"), "timings": ("plan", "stream", "preview"),
              "fap": ("stream",), "trajectory": ("stream",)}
    own = {("plan", "wav"), ("say", "wav")}       # plan plays no audio; say's --wav is an output
    from animatronic.resolver import OPTIONS
    for kind, commands in takers.items():
        for command in commands:
            options = declared(command)
            for dest in BY_NAME[kind].options:
                if (command, dest) in own:
                    continue
                flag = OPTIONS[dest].flag
                assert flag in options, f"{command} does not take {flag} of {kind}"
                help_text = OPTIONS[dest].help() if callable(OPTIONS[dest].help) else OPTIONS[dest].help
                assert options[flag] == help_text, (command, flag)
    assert "--fallback" in declared("say")               # its own messages may suggest it
    assert "--robot" in declared("stream")


def two_phone_params(tmp_path) -> Path:
    """docs/cli.md's two-phone parameter file: Festival's Italian gives labels it lacks."""
    page = (ROOT / "docs" / "cli.md").read_text(encoding="utf-8")
    block = next(b for b in re.findall(r"```yaml\n(.*?)```", page, flags=re.S)
                 if b.lstrip().startswith("# A two-phone excerpt"))
    path = tmp_path / "two.yaml"
    path.write_text(block, encoding="utf-8")
    return path


def test_say_takes_fallback_and_it_reaches_the_plan(tmp_path):
    params = two_phone_params(tmp_path)
    without = cli("say", "papà", "--params", str(params), "--port", "sim", "--no-audio")
    assert without.returncode == 2 and "not in" in error_line(without)
    timings = tmp_path / "papa.segs"
    proc = cli("say", "papà", "--params", str(params), "--fallback", "a", "--port", "sim", "--no-audio",
               "--timings", str(timings))
    assert proc.returncode == 0, proc.stderr
    assert "stream: first frame" in proc.stderr
    bad = cli("say", "papà", "--params", str(params), "--fallback", "zz", "--port", "sim", "--no-audio")
    assert bad.returncode == 2 and error_line(bad).startswith("error: --fallback: 'zz' is not a phoneme")
    assert "stream:" not in bad.stderr and "neutral" not in bad.stderr   # refused before the bus opened


def test_stream_without_robot_uses_the_shipped_head_as_say_and_serve_do():
    proc = cli("stream", str(PAPA), "--port", "sim", "--no-audio")
    assert proc.returncode == 0, proc.stderr
    assert "stream: first frame" in proc.stderr


def test_stream_reads_a_foreign_phone_set_as_plan_and_preview_do(tmp_path):
    """stream alone skipped the phone-set guess: MOCHA labels were an unknown-label error there."""
    lab = tmp_path / "mocha.lab"  # MOCHA-TIMIT labels, seconds
    lab.write_text("0 0.25 sil\n0.25 0.35 dh\n0.35 0.42 i\n0.42 0.5 s\n0.5 0.6 @\n0.6 0.8 sil\n")
    proc = cli("stream", str(lab), "--lang", "en", "--port", "sim", "--no-audio")
    assert proc.returncode == 0, proc.stderr
    assert "labels read as phone set mocha" in proc.stderr


def test_speed_has_one_range_and_one_message():
    low, tiny = cli("say", "Ciao", "--speed", "0"), cli("say", "Ciao", "--speed", "0.1")
    assert error_line(low) == "error: --speed: 0 is outside 0.25..4 (the speech rate factors festival speaks; 1 is its normal rate)"
    assert error_line(tiny) == error_line(low).replace(": 0 is", ": 0.1 is")
    espeak = cli("preview", "Ciao", "-o", os.devnull, "--tts", "espeak", "--speed", "3")
    assert error_line(espeak).startswith("error: --speed: 3 is outside 0.457..2.57 (the speech rate factors espeak")


def test_the_head_and_serve_name_the_protocol_field_not_a_flag():
    from animatronic.engine.params import load_default_params
    from animatronic.head.prepare import Planner
    from animatronic.paths import default_robot
    from calib.robot import load_robot
    params = load_default_params("it")
    planner = Planner(load_robot(default_robot(), channels=params.channels), params)
    try:
        with pytest.raises(ConfigError) as e:
            planner.say("Ciao", speed=9)
        assert str(e.value).startswith("speed: 9 is outside 0.25..4")
        with pytest.raises(ConfigError) as e:
            planner.say("Ciao", voice="kal_diphone")
        assert str(e.value) == "voice: kal_diphone speaks 'en', not lang 'it'"
        with pytest.raises(ConfigError) as e:
            planner.play(str(PAPA), None, fmt="nonsense")
        assert str(e.value).startswith("format: 'nonsense' is not one of auto")
    finally:
        planner.close()


def unwritable_dir() -> str:
    """A folder that exists and refuses new files even to root (sysfs), or skip."""
    try:
        fd = os.open("/sys/animatronic-probe", os.O_CREAT | os.O_WRONLY, 0o600)
    except OSError:
        return "/sys"
    os.close(fd)
    os.unlink("/sys/animatronic-probe")
    pytest.skip("/sys takes new files here")


def test_an_output_that_cannot_be_written_is_refused_before_anything_moves(tmp_path):
    where = unwritable_dir()
    trace = f"{where}/x.csv"
    proc = cli("say", "Il papà mangia una mela buona.", "--trace", trace, "--port", "sim", "--no-audio")
    assert proc.returncode == 2
    assert error_line(proc).startswith(f"error: --trace {trace}: cannot write there")
    assert "stream:" not in proc.stderr                 # nothing was streamed first
    plot = cli("stream", str(PAPA), "--plot", f"{where}/x.png", "--port", "sim", "--no-audio")
    assert plot.returncode == 2 and error_line(plot).startswith(f"error: --plot {where}/x.png: cannot write")


def test_a_write_error_names_the_users_path_not_the_temporary_file(tmp_path):
    where = unwritable_dir()
    proc = cli("plan", str(PAPA), "-o", f"{where}/x.csv")
    assert proc.returncode == 2 and error_line(proc).startswith(f"error: -o {where}/x.csv: ")
    from animatronic.fileio import atomic_write
    with pytest.raises(OSError) as e:
        with atomic_write(f"{where}/y.csv") as f:
            f.write("x")
    assert e.value.filename == f"{where}/y.csv"


def test_a_zero_length_segment_is_an_error_naming_its_line(tmp_path):
    timings = tmp_path / "zero.lab"
    timings.write_text("0 0.1 #\n0.1 0.1 a\n0.1 0.3 a\n0.3 0.4 #\n")
    proc = cli("plan", str(timings))
    assert proc.returncode == 2
    assert error_line(proc) == (f"error: {timings}:2: segment 'a' has no duration (it starts and ends at "
                                "0.1 s): each segment must end after it starts")
    skipped = tmp_path / "sp.lab"          # HTK's skipped short pause marks nothing: still read
    skipped.write_text("0 0.1 #\n0.1 0.1 sp\n0.1 0.3 a\n0.3 0.4 #\n")
    assert cli("plan", str(skipped)).returncode == 0


def test_a_busy_listen_port_is_refused_before_the_servos_are_homed(tmp_path):
    taken = socket.socket()
    taken.bind(("127.0.0.1", 0))
    taken.listen()
    port = taken.getsockname()[1]
    trace = tmp_path / "trace.csv"
    try:
        proc = subprocess.run([sys.executable, "-m", "animatronic", "serve", "--port", "sim", "--no-audio",
                               "--listen", str(port), "--trace", str(trace)],
                              capture_output=True, text=True, timeout=120, stdin=subprocess.DEVNULL)
    finally:
        taken.close()
    assert proc.returncode == 2
    assert error_line(proc).startswith(f"error: --listen 127.0.0.1:{port}: cannot listen there")
    assert "ready" not in proc.stderr.splitlines() and not trace.exists()   # the bus never opened


def test_bare_animatronic_lists_the_commands():
    proc = subprocess.run([sys.executable, "-m", "animatronic"], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0 and proc.stderr == ""
    for name in COMMANDS:
        assert re.search(rf"^\s+{re.escape(name)}\b", proc.stdout, flags=re.M), name


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_help_cites_no_file_the_repository_lacks(command):
    proc = subprocess.run([sys.executable, "-m", "animatronic", command, "--help"], capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 0
    # A path into the repository (docs/cli.md), or a bare page name such as the reference documents
    # beside the repository that a clone does not have; an output's file name (fit's REPORT.md
    # metavar) is neither.
    cited = set(re.findall(r"[\w.-]+/[\w./-]+\.md\b", proc.stdout))
    cited |= {name for name in re.findall(r"\b[A-Z_0-9]+\.md\b", proc.stdout) if name != "REPORT.md"}
    missing = [c for c in cited if not (ROOT / c).exists()]
    assert not missing, f"{command} --help cites {missing}"


def test_fallback_reaches_espeaks_phone_set_mapping(tmp_path, monkeypatch):
    """espeak-ng's phonemes go through a phone set whose error says "give a fallback": --fallback
    (preview, say) now reaches that mapping instead of only the planner."""
    from animatronic.errors import TimingError
    from animatronic.resolver import Request, resolve
    from animatronic.tts import espeak
    shipped = ROOT / "config" / "phonesets" / "espeak-it.yaml"
    lacking = tmp_path / "espeak-it-without-a.yaml"
    lacking.write_text(shipped.read_text(encoding="utf-8").replace("\n  a: a\n", "\n"), encoding="utf-8")
    monkeypatch.setitem(espeak.PHONESET_FOR_LANG, "it", str(lacking))
    with pytest.raises(TimingError, match="give a fallback"):
        resolve(Request("papà", ("text",), tts="espeak"))
    got = resolve(Request("papà", ("text",), tts="espeak", fallback="e"))
    assert "e" in {s.label for s in got.segments} and "a" not in {s.label for s in got.segments}
