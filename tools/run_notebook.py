#!/usr/bin/env python3
"""Runs one pipeline notebook: tools/run_notebook.py SOURCE EXECUTED [-p NAME VALUE ...]

papermill executes SOURCE into EXECUTED in the project's kernel; nbstripout then removes
what changes from run to run though the results do not (papermill's and Jupyter's
timestamps and durations, the kernel's random cell ids), keeping every output, so the
executed notebook is byte-identical whenever its results are.

* The working copy's own code: the kernel imports ``dpmpbkit`` from ``./src`` of the working
  copy the stage runs in (DVC runs the command there), not from the folder the shared venv's
  editable install points to; the package refuses to import from anywhere else
  (``DPMPBKIT_SOURCE``), so a copy of the project (a DVC queue workspace, a sweep's copy)
  never runs another copy's code.
* The stage dies with DVC: when the DVC process above it (or the process that started this
  one) goes away, papermill and its kernel are stopped and this exits 143.
* Nothing left behind: papermill's kernel connection files and every temporary file of the
  stage go into a private temporary folder, removed at the end.
* Kernels launched at the same moment (two stages in parallel) can race for the same TCP
  ports, and then one never answers ("Kernel didn't respond in 60 seconds", before any cell
  ran): that start, and only that, is tried again, at most 3 times.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

RETRY_ON = ("Kernel didn't respond in", "Kernel died before replying to kernel_info")
STRIP_KEYS = ("metadata.papermill.start_time metadata.papermill.end_time metadata.papermill.duration "
              "metadata.papermill.environment_variables cell.metadata.papermill cell.metadata.execution")


def _proc_stat(pid: int) -> tuple[int, str] | None:
    """(parent pid, start time) of ``pid`` from /proc, or None when it is gone (or no /proc)."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return None
    return int(fields[1]), fields[19]


def _cmdline(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
    except OSError:
        return ""


def watched_ancestors() -> list[tuple[int, str | None]]:
    """The processes whose end must end this stage: the ancestors up to the nearest DVC process
    (at most 4 levels; just the parent when none is DVC), each with its start time so that
    a reused pid is not taken for the same process."""
    chain, pid = [], os.getppid()
    for _ in range(4):
        stat = _proc_stat(pid)
        if stat is None:
            break
        chain.append((pid, stat[1]))
        if "dvc" in [os.path.basename(word) for word in _cmdline(pid).split(" ")[:2]]:
            return chain
        pid = stat[0]
    return chain[:1] or [(os.getppid(), None)]


def _alive(pid: int, started: str | None) -> bool:
    if started is None:  # no /proc: the parent is gone once this process was handed to another
        return os.getppid() == pid
    stat = _proc_stat(pid)
    return stat is not None and stat[1] == started


def _stop(proc: subprocess.Popen) -> None:
    """Papermill and its kernel (in its own session, so signalled by pid) stopped."""
    kernels = [pid for pid in _descendants(proc.pid)]
    for pid in [proc.pid, *kernels]:
        try:
            os.kill(pid, signal.SIGTERM)
        except ProcessLookupError:
            pass
    try:
        proc.wait(timeout=5)
    except subprocess.TimeoutExpired:
        proc.kill()
    for pid in kernels:
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass


def _descendants(root: int) -> list[int]:
    children: dict[int, list[int]] = {}
    for entry in Path("/proc").glob("[0-9]*") if Path("/proc").is_dir() else []:
        stat = _proc_stat(int(entry.name))
        if stat is not None:
            children.setdefault(stat[0], []).append(int(entry.name))
    out, todo = [], [root]
    while todo:
        for child in children.get(todo.pop(), []):
            out.append(child)
            todo.append(child)
    return out


def _die_with_parent() -> None:
    """In the child (Linux): SIGTERM when this runner dies, however it dies (PR_SET_PDEATHSIG)."""
    try:
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGTERM)
    except (OSError, AttributeError):
        pass


RUNNING: list[subprocess.Popen] = []  # papermill, while it runs (stopped on SIGTERM)


def _terminated(signum, frame):
    for proc in RUNNING:
        _stop(proc)
    raise SystemExit(143)


def run_papermill(args: list[str], env: dict, ancestors) -> tuple[int, str]:
    """papermill with ``args``, its stderr shown as it comes and returned; stopped (status
    143) as soon as a watched ancestor is gone."""
    proc = subprocess.Popen(["papermill", *args], env=env, stderr=subprocess.PIPE, text=True, errors="replace",
                            preexec_fn=_die_with_parent if sys.platform.startswith("linux") else None)
    RUNNING[:] = [proc]
    lost = threading.Event()

    def watch():
        while proc.poll() is None:
            if not all(_alive(pid, started) for pid, started in ancestors):
                lost.set()
                _stop(proc)
                return
            time.sleep(0.5)

    threading.Thread(target=watch, daemon=True).start()
    tail = []
    for line in proc.stderr:
        sys.stderr.write(line)
        tail = (tail + [line])[-200:]
    proc.wait()
    RUNNING.clear()
    if lost.is_set():
        print("run_notebook.py: the DVC process that ran this stage is gone; stopped papermill and its kernel",
              file=sys.stderr)
        return 143, "".join(tail)
    return proc.returncode, "".join(tail)


def main(argv: list[str]) -> int:
    if len(argv) < 2:
        print("usage: tools/run_notebook.py SOURCE EXECUTED [-p NAME VALUE ...]", file=sys.stderr)
        return 2
    source_nb, executed_nb, *rest = argv
    signal.signal(signal.SIGTERM, _terminated)
    ancestors = watched_ancestors()
    source = Path.cwd().resolve() / "src"
    if not (source / "dpmpbkit" / "__init__.py").exists():
        print(f"run_notebook.py: {source}/dpmpbkit does not exist: run the stage from the project's root",
              file=sys.stderr)
        return 2
    private_tmp = tempfile.mkdtemp(prefix="dpmpbkit-stage-")
    env = dict(os.environ, DPMPBKIT_SOURCE=str(source), TMPDIR=private_tmp,
               PYTHONPATH=os.pathsep.join([str(source), *filter(None, [os.environ.get("PYTHONPATH")])]))
    where = subprocess.run(["python", "-c", "import dpmpbkit; print(dpmpbkit.__file__)"], env=env,
                           capture_output=True, text=True)
    if where.returncode != 0:  # the package's own check (DPMPBKIT_SOURCE), or no dpmpbkit at all
        shutil.rmtree(private_tmp, ignore_errors=True)
        last = (where.stderr.strip().splitlines() or ["no output"])[-1]
        print(f"run_notebook.py: the stage's Python cannot import this working copy's dpmpbkit ({last})",
              file=sys.stderr)
        return 2
    Path(executed_nb).parent.mkdir(parents=True, exist_ok=True)
    args = ["--kernel", "dpmpbkit", "--log-level", "WARNING", "--cwd", ".", source_nb, executed_nb, *rest]
    try:
        for attempt in (1, 2, 3):
            status, log = run_papermill(args, env, ancestors)
            if status == 0 or status == 143:
                break
            if attempt < 3 and any(text in log for text in RETRY_ON):
                print(f"run_notebook.py: the kernel did not start (attempt {attempt} of 3); starting it again",
                      file=sys.stderr)
                continue
            return status
        if status:
            return status
        return subprocess.run(["nbstripout", "--keep-output", "--keep-count", "--extra-keys", STRIP_KEYS,
                               executed_nb], env=env).returncode
    finally:
        shutil.rmtree(private_tmp, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
