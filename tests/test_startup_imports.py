"""A command's start-up imports only what that run needs: the first frame of `say` waits for them.

Found running the README as a newcomer: `say` without `--fap` checked its FAP options by
importing the FAP converter, which imports scipy.signal: about 2 s on a busy machine before the
first frame (272 ms before). The checks now import the converter only when `--fap` or `--fps` is
given.
"""

from __future__ import annotations

import subprocess
import sys

CHECK = """
import argparse, sys
from animatronic import options
args = argparse.Namespace(fap=None, fps=None, fapu=None, fap_lower_lip="absolute")
options.check_fap(args, wav_beside=True)
heavy = sorted(m for m in ("animatronic.fap.convert", "animatronic.fap.resample", "scipy.signal")
               if m in sys.modules)
assert not heavy, heavy
"""


def test_fap_option_checks_without_fap_import_no_converter():
    run = subprocess.run([sys.executable, "-c", CHECK], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
