"""tools/run_notebook.py: a kernel that never answered is started again (and only then); a
working copy runs its own code; the stage dies with DVC; nothing is left in the temp folder."""

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import nbformat
import pytest

from conftest import ROOT

RUNNER = ROOT / "tools" / "run_notebook.py"
# runs the runner with papermill replaced: it fails with $MSG the first $FAILS times, then writes the notebook
FAKE_PAPERMILL = f"""
import os, sys
import nbformat
sys.path.insert(0, {str(RUNNER.parent)!r})
import run_notebook
calls = []

def papermill(args):
    calls.append(args)
    if len(calls) <= int(os.environ["FAILS"]):
        return 1, "RuntimeError: " + os.environ["MSG"]
    nbformat.write(nbformat.v4.new_notebook(), sys.argv[2])
    return 0, ""

status = run_notebook.main(sys.argv[1:], execute=papermill)
open("calls", "w").write(str(len(calls)))
sys.exit(status)
"""


def working_copy(folder: Path, marker: str) -> Path:
    """A copy of the project's package under ``folder``/src, with ``marker`` in one of its modules."""
    shutil.copytree(ROOT / "src", folder / "src", ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    names = folder / "src" / "dpmpbkit" / "names.py"
    names.write_text(names.read_text() + f"\nWORKING_COPY_MARKER = {marker!r}\n")
    return folder


def notebook(path: Path, code: str) -> Path:
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_code_cell(code)]
    nb.metadata["kernelspec"] = {"name": "dpmpbkit", "display_name": "Python (dpmpbkit)", "language": "python"}
    nbformat.write(nb, path)
    return path


@pytest.mark.parametrize("fails, message, code, calls", [
    (1, "Kernel didn't respond in 60 seconds", 0, 2),  # a kernel that never answered: started again
    (5, "Kernel didn't respond in 60 seconds", 1, 3),  # at most three times
    (1, "PapermillExecutionError: cell 3 raised", 1, 1),  # a cell that failed: not run again
])
def test_a_kernel_that_never_answered_is_started_again(tmp_path, fails, message, code, calls):
    (tmp_path / "src").symlink_to(ROOT / "src")
    (tmp_path / "fake.py").write_text(FAKE_PAPERMILL)
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}:{os.environ['PATH']}", FAILS=str(fails), MSG=message)
    out = subprocess.run([sys.executable, "fake.py", "in.ipynb", str(tmp_path / "out.ipynb"), "-p", "seed", "0"],
                         cwd=tmp_path, env=env, capture_output=True, text=True)
    assert out.returncode == code, out.stderr
    assert int((tmp_path / "calls").read_text()) == calls
    assert (tmp_path / "out.ipynb").exists() == (code == 0)


def test_a_second_working_copy_sharing_the_venv_runs_its_own_code(tmp_path):
    copy = working_copy(tmp_path / "copy", marker="the copy's code")
    notebook(copy / "nb.ipynb", "import dpmpbkit, dpmpbkit.names\n"
                                "print(dpmpbkit.__file__)\nprint(dpmpbkit.names.WORKING_COPY_MARKER)")
    temp = tmp_path / "temp"
    temp.mkdir()
    # as make and a DVC queue would leave it: the original's src on PYTHONPATH, the venv's editable install
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}:{os.environ['PATH']}", PYTHONPATH=str(ROOT / "src"),
               TMPDIR=str(temp))
    out = subprocess.run([sys.executable, str(RUNNER), "nb.ipynb", "out.ipynb"], cwd=copy, env=env,
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    text = (copy / "out.ipynb").read_text()
    assert str(copy / "src" / "dpmpbkit" / "__init__.py") in text and "the copy's code" in text
    assert list(temp.iterdir()) == []  # no kernel connection file, no private temp folder left


def test_the_kernel_speaks_over_ipc_sockets_in_the_private_folder(tmp_path):
    """No TCP port to race for, no "running over TCP without encryption" line in every stage log, no socket
    file left in the project (the temporary folder's path short enough for a socket's)."""
    notebook(tmp_path / "nb.ipynb", "import glob, json, os\n"
                                    "print(json.load(open(glob.glob(os.environ['TMPDIR'] + '/*.json')[0]))['transport'])")
    out = subprocess.run([sys.executable, str(RUNNER), str(tmp_path / "nb.ipynb"), str(tmp_path / "out.ipynb")],
                         cwd=ROOT, env=dict(os.environ, TMPDIR="/tmp"), capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert "ipc" in (tmp_path / "out.ipynb").read_text()
    assert "IPKernelApp" not in out.stderr and not list(ROOT.glob("kernel-ipc*")), out.stderr


def test_the_package_refuses_to_run_another_copys_code():
    env = dict(os.environ, DPMPBKIT_SOURCE="/elsewhere/src", PYTHONPATH=str(ROOT / "src"))
    out = subprocess.run([sys.executable, "-c", "import dpmpbkit"], env=env, capture_output=True, text=True)
    assert out.returncode != 0 and "but this stage runs in the working copy /elsewhere/src" in out.stderr


def test_a_working_copy_without_its_own_package_stops_with_one_line(tmp_path):
    out = subprocess.run([sys.executable, str(RUNNER), "nb.ipynb", "out.ipynb"], cwd=tmp_path, capture_output=True,
                         text=True)
    assert out.returncode == 2 and out.stderr.count("\n") == 1 and "src/dpmpbkit does not exist" in out.stderr


def _gone(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return True
    return state == "Z"


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="needs /proc")
def test_papermill_and_its_kernel_die_with_dvc(tmp_path):
    copy = working_copy(tmp_path / "copy", marker="m")
    notebook(copy / "nb.ipynb", "import os, time\nopen('kernel.pid', 'w').write(str(os.getpid()))\ntime.sleep(120)")
    temp = tmp_path / "temp"
    temp.mkdir()
    fake_dvc = tmp_path / "bin" / "dvc"  # stands for DVC: a process named dvc that runs the stage's command
    fake_dvc.parent.mkdir()
    fake_dvc.write_text(f"import subprocess, sys\nsubprocess.run([sys.executable, {str(RUNNER)!r}, 'nb.ipynb', "
                        f"'out.ipynb'])\n")
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}:{os.environ['PATH']}", TMPDIR=str(temp))
    dvc = subprocess.Popen([sys.executable, str(fake_dvc)], cwd=copy, env=env, stderr=subprocess.DEVNULL)
    try:
        for _ in range(240):
            if (copy / "kernel.pid").exists() and (copy / "kernel.pid").read_text():
                break
            time.sleep(0.5)
        kernel = int((copy / "kernel.pid").read_text())
        papermill = int(Path(f"/proc/{kernel}/stat").read_text().rsplit(")", 1)[1].split()[1])
        dvc.send_signal(signal.SIGKILL)
        dvc.wait()
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline and not (_gone(kernel) and _gone(papermill)):
            time.sleep(0.2)
        assert _gone(kernel) and _gone(papermill)
        time.sleep(1)  # the runner removes its private temp folder as it exits
        assert list(temp.iterdir()) == []
    finally:
        dvc.kill()
