#!/usr/bin/env python3
"""Runs one pipeline notebook: tools/run_notebook.py SOURCE EXECUTED [-p NAME VALUE ...]

papermill executes SOURCE into EXECUTED in the project's kernel (papermill's own command line,
run in this process); nbstripout then removes what changes from run to run though the results
do not (papermill's and Jupyter's timestamps and durations, the kernel's random cell ids),
keeping every output, so the executed notebook is byte-identical whenever its results are.

* The working copy's own code: the kernel imports ``dpmpbkit`` from ``./src`` of the working
  copy the stage runs in (DVC runs the command there), not from the folder the shared venv's
  editable install points to; the package refuses to import from anywhere else
  (``DPMPBKIT_SOURCE``), so a copy of the project (a DVC queue workspace, a sweep's copy)
  never runs another copy's code.
* The stage dies with DVC: when the DVC process above it (or the process that started this
  one) goes away, or on SIGTERM, the kernel is stopped and this exits 143.
* The same numbers on any x86-64 machine: the kernel starts with the numerics pinned
  (``dpmpbkit.numerics``: numba's target, numpy's and torch's CPU dispatch).
* Start-up is most of a small stage's time: papermill and nbstripout run in this process
  (one Python, one import of nbformat, not three), and jsonschema's optional "iri" format
  check is not imported (below).
* Nothing left behind: papermill's kernel connection files and every temporary file of the
  stage go into a private temporary folder, removed at the end; one left by a runner that was
  killed outright (``kill -9``) is removed by the next runner.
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
import traceback
from pathlib import Path

# jsonschema (under nbformat, which papermill and nbstripout read notebooks with) imports
# rfc3987_syntax, when it is installed, for its "iri" format check, and that builds a Lark
# grammar at import: 1.7 s of every stage. No notebook schema uses the format; jsonschema
# skips the check when the import fails, which None in sys.modules makes it do.
sys.modules.setdefault("rfc3987_syntax", None)

RETRY_ON = ("Kernel didn't respond in", "Kernel died before replying to kernel_info")
STRIP_KEYS = ("metadata.papermill.start_time metadata.papermill.end_time metadata.papermill.duration "
              "metadata.papermill.environment_variables cell.metadata.papermill cell.metadata.execution")


def _proc_stat(pid: int) -> tuple[int, str] | None:
    """(parent pid, start time) of ``pid`` from /proc, or None when it is gone (or no /proc)."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text(encoding="utf-8").rsplit(")", 1)[1].split()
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


def stop_kernels() -> None:
    """Every process this runner started (the kernel, in its own session: signalled by pid)."""
    for pid in _descendants(os.getpid()):
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass


PRIVATE_TMP: list[str] = []  # the stage's private temporary folder, removed however the stage ends
TMP_PREFIX = "dpmpbkit-stage-"  # + the runner's pid + "-": a folder whose runner is gone is stale


def remove_stale_folders(tmp_root: str | None = None) -> list[str]:
    """The private folders of runners that are gone (killed with -9: no chance to clean up), removed;
    returns their paths. A folder whose runner is alive, or whose name carries no pid, is left alone."""
    removed = []
    for folder in Path(tmp_root or tempfile.gettempdir()).glob(TMP_PREFIX + "*"):
        pid = folder.name[len(TMP_PREFIX):].split("-", 1)[0]
        if folder.is_dir() and pid.isdigit() and not Path(f"/proc/{pid}").exists():
            shutil.rmtree(folder, ignore_errors=True)
            removed.append(str(folder))
    return removed


def _end(status: int, message: str | None = None) -> None:
    """Stop the kernel, remove the private temporary folder and exit now with ``status``."""
    stop_kernels()
    if message:
        print(message, file=sys.stderr, flush=True)
    for folder in PRIVATE_TMP:
        shutil.rmtree(folder, ignore_errors=True)
    os._exit(status)


def _terminated(signum, frame):
    _end(143)


def watch(ancestors) -> None:
    """In a thread: end the stage (status 143) as soon as a watched ancestor is gone."""
    while True:
        if not all(_alive(pid, started) for pid, started in ancestors):
            _end(143, "run_notebook.py: the DVC process that ran this stage is gone; stopped papermill and its kernel")
        time.sleep(0.5)


def _pinned_env(source: Path) -> dict[str, str]:
    """The working copy's pinned numerics (dpmpbkit/numerics.py, loaded alone: no package import here),
    for the kernel: set before it starts, so they hold whatever it imports first. A value set already wins."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("_dpmpbkit_numerics", source / "dpmpbkit" / "numerics.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return {k: v for k, v in module.pinned_env().items() if k not in os.environ}


def _ipc_in_private_folder(mixin) -> None:
    """The kernel's IPC sockets go beside its connection file, in the stage's private folder (their default,
    "kernel-ipc", is relative to the project's root, where a killed stage would leave them)."""
    def ip_default(self):
        return os.path.join(PRIVATE_TMP[0], "kernel-ipc")

    for cls in [mixin, *_subclasses(mixin)]:  # traitlets looks the default up in each class's own table
        for table in ("_trait_default_generators", "_all_trait_default_generators"):
            generators = cls.__dict__.get(table)
            if generators is not None and "ip" in generators:
                generators["ip"] = ip_default


def _subclasses(cls) -> list:
    out = []
    for sub in cls.__subclasses__():
        out += [sub, *_subclasses(sub)]
    return out


def run_papermill(args: list[str]) -> tuple[int, str]:
    """papermill's own command line with ``args``, in this process: (exit status, the error's
    text, empty on success). A failed cell prints papermill's traceback, status 1."""
    import nbclient.exceptions
    from jupyter_client.connect import ConnectionFileMixin
    from papermill.cli import papermill as papermill_cli

    # the kernel talks over local (IPC) sockets in the private folder, not TCP ports: no port race between
    # two stages, and no "running over TCP without encryption" warning in every log; TCP where the folder's
    # path is too long for a socket's (about 107 bytes on Linux)
    if PRIVATE_TMP and len(os.path.join(PRIVATE_TMP[0], "kernel-ipc-65535").encode()) <= 100:
        ConnectionFileMixin.class_traits()["transport"].default_value = "ipc"
        _ipc_in_private_folder(ConnectionFileMixin)

    try:
        papermill_cli.main(args=args, prog_name="papermill", standalone_mode=False)
    except SystemExit as exc:  # papermill's own exits (138: the kernel died)
        return (exc.code if isinstance(exc.code, int) else 1), ""
    except nbclient.exceptions.DeadKernelError:
        traceback.print_exc()
        return 138, "dead kernel"
    except Exception as exc:  # noqa: BLE001 (a failed cell, a kernel that never answered: papermill's exit 1)
        traceback.print_exc()
        return 1, f"{type(exc).__name__}: {exc}"
    return 0, ""


def strip(executed_nb: str) -> None:
    """What changes from run to run though the results do not, removed (nbstripout --keep-output
    --keep-count --extra-keys STRIP_KEYS)."""
    import nbformat
    from nbstripout import strip_output

    nb = nbformat.read(executed_nb, as_version=nbformat.NO_CONVERT)
    nbformat.write(strip_output(nb, keep_output=True, keep_count=True, keep_id=False, extra_keys=STRIP_KEYS.split()),
                   executed_nb)


def main(argv: list[str], execute=run_papermill) -> int:
    if len(argv) < 2:
        print("usage: tools/run_notebook.py SOURCE EXECUTED [-p NAME VALUE ...]", file=sys.stderr)
        return 2
    source_nb, executed_nb, *rest = argv
    source = Path.cwd().resolve() / "src"
    if not (source / "dpmpbkit" / "__init__.py").exists():
        print(f"run_notebook.py: {source}/dpmpbkit does not exist: run the stage from the project's root",
              file=sys.stderr)
        return 2
    remove_stale_folders()
    private_tmp = tempfile.mkdtemp(prefix=f"{TMP_PREFIX}{os.getpid()}-")
    PRIVATE_TMP[:] = [private_tmp]
    signal.signal(signal.SIGTERM, _terminated)
    threading.Thread(target=watch, args=(watched_ancestors(),), daemon=True).start()
    env = dict(os.environ, **_pinned_env(source), DPMPBKIT_SOURCE=str(source), TMPDIR=private_tmp,
               PYTHONPATH=os.pathsep.join([str(source), *filter(None, [os.environ.get("PYTHONPATH")])]))
    try:
        where = subprocess.run(["python", "-c", "import dpmpbkit; print(dpmpbkit.__file__)"], env=env,
                               capture_output=True, text=True)
        if where.returncode != 0:  # the package's own check (DPMPBKIT_SOURCE), or no dpmpbkit at all
            last = (where.stderr.strip().splitlines() or ["no output"])[-1]
            print(f"run_notebook.py: the stage's Python cannot import this working copy's dpmpbkit ({last})",
                  file=sys.stderr)
            return 2
        os.environ.update(env)  # for the kernel papermill starts from this process
        tempfile.tempdir = private_tmp
        Path(executed_nb).parent.mkdir(parents=True, exist_ok=True)
        args = ["--kernel", "dpmpbkit", "--log-level", "WARNING", "--cwd", ".", source_nb, executed_nb, *rest]
        for attempt in (1, 2, 3):
            status, error = execute(args)
            if status == 0:
                break
            if attempt < 3 and any(text in error for text in RETRY_ON):
                stop_kernels()
                print(f"run_notebook.py: the kernel did not start (attempt {attempt} of 3); starting it again",
                      file=sys.stderr)
                continue
            return status
        strip(executed_nb)
        return 0
    finally:
        shutil.rmtree(private_tmp, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
