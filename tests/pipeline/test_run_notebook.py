"""tools/run_notebook.sh starts a kernel again when it never answered, and only then."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import ROOT

FAKE_PAPERMILL = """#!/usr/bin/env bash
# fails with $MSG the first $FAILS calls (counted in $COUNTER), then writes the executed notebook ($8)
n=$(cat "$COUNTER" 2>/dev/null || echo 0); echo $((n + 1)) > "$COUNTER"
if [[ $n -lt $FAILS ]]; then echo "RuntimeError: $MSG" >&2; exit 1; fi
echo '{"cells": [], "metadata": {}, "nbformat": 4, "nbformat_minor": 5}' > "$8"
"""


@pytest.mark.parametrize("fails, message, code, calls", [
    (1, "Kernel didn't respond in 60 seconds", 0, 2),  # a kernel that never answered: started again
    (5, "Kernel didn't respond in 60 seconds", 1, 3),  # at most three times
    (1, "PapermillExecutionError: cell 3 raised", 1, 1),  # a cell that failed: not run again
])
def test_a_kernel_that_never_answered_is_started_again(tmp_path, fails, message, code, calls):
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    (bin_dir / "papermill").write_text(FAKE_PAPERMILL)
    (bin_dir / "papermill").chmod(0o755)
    env = dict(os.environ, PATH=f"{bin_dir}:{Path(sys.executable).parent}:{os.environ['PATH']}",
               COUNTER=str(tmp_path / "calls"), FAILS=str(fails), MSG=message)
    out = subprocess.run(["bash", str(ROOT / "tools" / "run_notebook.sh"), "in.ipynb", str(tmp_path / "out.ipynb"),
                          "-p", "seed", "0"], cwd=tmp_path, env=env, capture_output=True, text=True)
    assert out.returncode == code, out.stderr
    assert int((tmp_path / "calls").read_text()) == calls
    assert (tmp_path / "out.ipynb").exists() == (code == 0)
