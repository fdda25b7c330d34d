"""Sweeps: the pipeline once per variant of params and seed, each in its own working copy.

``python -m dpmpbkit sweep NAME -S key=v1,v2 [-S key=...] --seeds 0 1 2 [--stages S ...]
[--report REF ...] [--executor local|ray] [--address ADDR] [--jobs N]``

A variant takes one value of every ``-S`` key (the variants are their product); each variant
× seed is a task. A task copies the project (what git tracks, and what it would track) into
``.dvc/tmp/sweeps/NAME/<variant>/seed-<n>/``, writes the variant's values and the seed into
that copy's params.yaml, checks it (``check-params``) and runs ``dvc repro`` there: the named
stages and what they need, or every stage. The copy runs its own code (tools/run_notebook.py
puts its ``src`` first). The metric files of the stages it ran come back as text and land in
``metrics/ablations/NAME/<variant>/seed-<n>/`` (committed) only when the task succeeded, each
seed's folder written whole or not at all, with ``manifest.json``: the command, each variant's
seeds, the values the report shows and each task's key. A task whose key (the code, the
params, the variant, the seed, the stages) is the manifest's is not run again. Every copy uses the
project's DVC cache: a stage whose code, deps and params were run before (by the project or by another
task, e.g. the stages upstream of the one a variant changes) is restored from DVC's run-cache, not run.

Executors: ``local`` runs ``--jobs`` tasks at a time here; ``ray``, each task a Ray task on a
local Ray (``--jobs`` CPUs) or a cluster (``--address``; every node with the project at the same
path on a shared filesystem, and the same venv). A task that fails (a bad param, a failing stage,
a lost worker) is named with the end of its log; every other task's files are kept.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import shlex
import shutil
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path

import yaml

from .io import write_json
from .parallel import die_with_parent
from .sweep_executors import EXECUTORS, LOG_TAIL, local_executor, ray_executor
from .sweep_settings import Task, parse_settings, set_param, tasks_of  # noqa: F401 (the sweep's API)

ABLATIONS = Path("metrics/ablations")
WORK = Path(".dvc/tmp/sweeps")
PIPELINE = ("dvc.yaml", "params.yaml", "environment.txt")  # with every stage's deps: what a task's key hashes


class SweepFailed(RuntimeError):
    """Some of a sweep's tasks failed (named, with their logs); the others' files are in place."""


def project_files(root: Path) -> list[str]:
    """The project's files: what git tracks and what it would track (not what it ignores)."""
    out = subprocess.run(["git", "ls-files", "-co", "--exclude-standard", "-z"], cwd=root, capture_output=True)
    if out.returncode != 0:
        raise RuntimeError(f"{root} is not a git repository: a sweep copies the files git tracks or would track")
    out = out.stdout.decode()
    return sorted(f for f in out.split("\0") if f and (root / f).is_file())


def keyed_files(root: Path, files: list[str]) -> list[str]:
    """The files a stage's results can depend on: PIPELINE and every dep of dvc.yaml's stages (its
    code, notebooks and tools), but nothing under metrics/ (results and measurements, the sweeps'
    own among them, which only the report reads) and not the CLI above the stages."""
    deps, outs = set(PIPELINE), {"metrics"}
    for stage in yaml.safe_load((root / "dvc.yaml").read_text(encoding="utf-8"))["stages"].values():
        stage = stage.get("do", stage)
        deps |= {d for d in stage.get("deps", []) if isinstance(d, str) and "${" not in d}
        outs |= {next(iter(o)) if isinstance(o, dict) else o for kind in ("outs", "metrics", "plots")
                 for o in stage.get(kind, [])}

    def under(f, paths):
        return f in paths or any(f.startswith(d.rstrip("/") + "/") for d in paths)
    return [f for f in files if under(f, deps) and not under(f, outs)]


def code_key(root: Path, keyed: list[str], task: Task, stages: list[str] | None) -> str:
    """What a task's results depend on, hashed: the keyed files' bytes, the variant, the seed, the stages."""
    h = hashlib.sha256()
    for f in keyed:
        h.update(f.encode() + b"\0" + (root / f).read_bytes() + b"\0")
    h.update(json.dumps([task.values, task.seed, stages or []], sort_keys=True, default=str).encode())
    return h.hexdigest()


def prepare_copy(root: Path, files: list[str], copy: Path, task: Task) -> None:
    """``copy`` holds the project's files with the task's params, as a git + DVC repository of its
    own. A copy made before gets only the keyed files: its own dvc.lock and outputs stay, so DVC
    runs again only what changed."""
    made = copy / ".dvc" / "tmp" / "sweep-copy-made"  # a copy whose first, whole copy was interrupted is made again
    fresh = not made.exists()
    copy.mkdir(parents=True, exist_ok=True)
    for f in files if fresh else keyed_files(root, files):
        if not (root / f).is_file():  # an output the project's own run is making again: the copy makes its own
            continue
        dst = copy / f
        dst.parent.mkdir(parents=True, exist_ok=True)
        if not dst.exists() or dst.read_bytes() != (root / f).read_bytes():
            shutil.copy2(root / f, dst)
    for cached in root.glob("src/**/__pycache__/*.nb[ic]"):  # numba's compiled kernels, keyed by the sources' mtimes
        dst = copy / cached.relative_to(root)
        dst.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(cached, dst)
    params = yaml.safe_load((root / "params.yaml").read_text(encoding="utf-8"))
    params["seed"] = task.seed
    for key, value in task.values:
        set_param(params, key, value)
    (copy / "params.yaml").write_text(yaml.safe_dump(params, sort_keys=False), encoding="utf-8")
    if not (copy / ".git").exists():
        subprocess.run(["git", "init", "-q"], cwd=copy, check=True)
    made.parent.mkdir(parents=True, exist_ok=True)
    made.touch()
    # the project's DVC cache, run-cache included: a stage run before with the same code, deps and params
    # (by the project, or by another task: the other variants' unchanged upstream stages) is restored, not run
    (copy / ".dvc" / "config.local").write_text(f"[cache]\n    dir = {(root / '.dvc' / 'cache').resolve()}\n",
                                                encoding="utf-8")


def _ancestors(copy: Path, stages: list[str] | None, env: dict) -> list[str]:
    """The stages ``dvc repro STAGES`` runs (each named stage and every stage it needs), every stage without."""
    listed = subprocess.run([sys.executable, "-m", "dvc", "stage", "list", "--name-only"], cwd=copy, env=env,
                            capture_output=True, text=True, check=True).stdout.split()
    if not stages:
        return listed
    found = set()
    for stage in stages:
        dot = subprocess.run([sys.executable, "-m", "dvc", "dag", "--dot", stage], cwd=copy, env=env,
                             capture_output=True, text=True, check=True).stdout
        found |= set(re.findall(r'"([^"]+)"', dot))
    return sorted(found)


def metric_files(copy: Path, stages: list[str]) -> dict[str, str]:
    """The metric files (json under metrics/) that ``stages`` write, by path under metrics/, as text."""
    lock = yaml.safe_load((copy / "dvc.lock").read_text(encoding="utf-8"))["stages"]
    paths = [Path(entry["path"]) for stage in stages for entry in lock.get(stage, {}).get("outs", [])]
    return {str(path.relative_to("metrics")): (copy / path).read_text(encoding="utf-8") for path in paths
            if path.parts[:1] == ("metrics",) and path.suffix == ".json"}


def stage_counts(log: str) -> dict[str, int]:
    """How many stages a ``dvc repro`` log says it ran, and restored from DVC's run-cache."""
    return {"ran": len(re.findall(r"^Running stage '", log, re.M)),
            "restored": len(re.findall(r"^Stage '[^']+' is cached - skipping run", log, re.M))}


_STOPPING = threading.Event()  # set when the sweep is interrupted: no task step starts after it
_RUNNING: set[subprocess.Popen] = set()  # the task steps running now (local executor: this process's threads)
_RUNNING_LOCK = threading.Lock()


def stop_tasks() -> None:
    """Stop every running task step of this process and start no new one (an interrupted sweep)."""
    _STOPPING.set()
    with _RUNNING_LOCK:
        for proc in _RUNNING:
            proc.terminate()  # dvc, and the stage runner under it, end with it


def run_task(root: str, work: str, task: Task, stages: list[str] | None, files: list[str],
             run_cache: bool = True) -> dict:
    """One task in its working copy under ``work``: {"ok", "log", "metrics", "stages"} (stage_counts).
    Never raises for a failing pipeline (the log says why); the working copy stays for a look and for
    the next run. ``run_cache=False``: every stage the copy's own lock does not find up to date runs."""
    root_path = Path(root)
    copy = Path(work) / task.variant / f"seed-{task.seed}"
    source = str((copy / "src").resolve())  # the copy's own code, for check-params as for every stage
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}",
               PYTHONPATH=source, DPMPBKIT_SOURCE=source)
    log: list[str] = []

    def step(cmd: list[str]) -> bool:
        with _RUNNING_LOCK:
            if _STOPPING.is_set():
                log.append(f"$ {' '.join(cmd)}\nnot started: the sweep was interrupted")
                return False
            proc = subprocess.Popen(cmd, cwd=copy, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                    preexec_fn=die_with_parent)
            _RUNNING.add(proc)
        try:
            stdout, stderr = proc.communicate()
        finally:
            with _RUNNING_LOCK:
                _RUNNING.discard(proc)
        log.append(f"$ {' '.join(cmd)}\n{stdout}{stderr}")
        return proc.returncode == 0

    try:
        prepare_copy(root_path, files, copy, task)
        ok = step([sys.executable, "-m", "dpmpbkit", "check-params"])
        ok = ok and step([sys.executable, "-m", "dvc", "repro", *([] if run_cache else ["--no-run-cache"]),
                          *(stages or [])])
        metrics = metric_files(copy, _ancestors(copy, stages, env)) if ok else {}
    except (OSError, ValueError, subprocess.CalledProcessError, KeyError) as exc:
        log.append(f"{type(exc).__name__}: {exc}")
        ok, metrics = False, {}
    text = "\n".join(log)
    return {"ok": ok, "log": text[-LOG_TAIL:], "metrics": metrics, "stages": stage_counts(text)}


def write_seed(folder: Path, metrics: dict[str, str]) -> None:
    """A seed's metric files, whole: written into a temporary folder, then moved into place."""
    tmp = folder.with_name(folder.name + ".tmp")
    shutil.rmtree(tmp, ignore_errors=True)
    for rel, text in metrics.items():
        (tmp / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp / rel).write_text(text, encoding="utf-8")
    tmp.mkdir(parents=True, exist_ok=True)
    old = folder.with_name(folder.name + ".old")
    if folder.exists():
        folder.rename(old)
    tmp.rename(folder)
    shutil.rmtree(old, ignore_errors=True)


def _metric_outputs(defined: dict) -> set[str]:
    """The metric files dvc.yaml's stages write, as report references name them ("generalisation" for
    metrics/generalisation.json); a foreach stage's ``${item}`` paths are left out."""
    found = set()
    for stage in defined.values():
        body = stage.get("do", stage)
        for entry in [*body.get("outs", []), *body.get("metrics", [])]:
            path = next(iter(entry)) if isinstance(entry, dict) else entry
            if path.startswith("metrics/") and path.endswith(".json") and "${" not in path:
                found.add(path[len("metrics/"):-len(".json")])
    return found


def sweep(name: str, settings: list[str], seeds: list[int], stages: list[str] | None = None,
          report: list[str] | None = None, executor: str = "local", jobs: int = 2, address: str | None = None,
          root: str | Path = ".", progress: Callable[[str], None] = print,
          ablations_dir: str | Path | None = None, work_dir: str | Path | None = None, run_cache: bool = True) -> dict:
    """Run a sweep (module docstring); returns its manifest. Raises SweepFailed naming the failed tasks
    after every other task's files are in place. ``ablations_dir`` and ``work_dir`` (default: the
    project's metrics/ablations and .dvc/tmp/sweeps) hold the results and the working copies;
    ``run_cache=False`` runs every stage of a new copy (none restored from DVC's run-cache)."""
    root = Path(root).resolve()
    if not name or "/" in name or name.startswith("."):
        raise ValueError(f"sweep {name!r}: a name is one folder name (letters, digits, -, _)")
    if executor not in EXECUTORS:
        raise ValueError(f"--executor {executor}: choose one of {', '.join(EXECUTORS)}")
    if jobs < 1:
        raise ValueError(f"--jobs {jobs}: must be >= 1")
    if not seeds or not all(0 <= s < 2 ** 32 for s in seeds):
        raise ValueError(f"--seeds {seeds}: at least one, each in [0, 2**32) (the rule of seed)")
    parsed = parse_settings(settings)
    defined = yaml.safe_load((root / "dvc.yaml").read_text(encoding="utf-8"))["stages"]
    unknown = [s for s in stages or [] if s.split("@")[0] not in defined]
    if unknown:
        raise ValueError(f"--stages {' '.join(unknown)}: no such stage in dvc.yaml")
    base = yaml.safe_load((root / "params.yaml").read_text(encoding="utf-8"))
    for key, values in parsed:
        for value in values:
            set_param(json.loads(json.dumps(base)), key, value)  # an unknown key stops here
    from .analysis.report import Metrics, ReportError

    written = _metric_outputs(defined)
    for ref in report or []:  # each names a metrics file a stage writes (its values are checked per task)
        first = [p for p in ref.split("/") if p]
        if not any("/".join(first[:i]) in written for i in range(1, len(first))):
            raise ValueError(f"--report {ref}: names no metrics file of the pipeline (metrics/<file>.json a stage "
                             "of dvc.yaml writes, then its keys, e.g. generalisation/summary/ours_online/mean_ratio)")
    tasks = tasks_of(parsed, seeds)
    files = project_files(root)
    out_dir = Path(ablations_dir or root / ABLATIONS) / name
    work = Path(work_dir or root / WORK)
    manifest_path = out_dir / "manifest.json"
    old = json.loads(manifest_path.read_text(encoding="utf-8")) if manifest_path.exists() else {}
    keyed = keyed_files(root, files)
    keys = {t.name: code_key(root, keyed, t, stages) for t in tasks}
    todo = [t for t in tasks if old.get("tasks", {}).get(t.name) != keys[t.name]
            or not (out_dir / t.variant / f"seed-{t.seed}").is_dir()]
    for t in tasks:
        if t not in todo:
            progress(f"up to date {t.name}")
    failed: dict[str, str] = {}
    done_keys = {n: k for n, k in old.get("tasks", {}).items() if n in keys and k == keys[n]}
    t0 = time.monotonic()

    def on_done(task: Task, result: dict) -> None:
        if result["ok"]:
            folder = out_dir / task.variant / f"seed-{task.seed}"
            write_seed(folder, result["metrics"])
            try:  # every --report value must be there, or the report of this ablation could not be made
                for ref in report or []:
                    Metrics(folder).value(ref)
            except ReportError as exc:
                shutil.rmtree(folder, ignore_errors=True)
                result = {**result, "ok": False, "log": f"--report: {exc}"}
        if result["ok"]:
            done_keys[task.name] = keys[task.name]
            n = result["stages"]
            progress(f"[{(time.monotonic() - t0) / 60:5.1f} min] done   {task.name} ({n['ran']} stage(s) run, "
                     f"{n['restored']} restored from DVC's run-cache)")
        else:
            failed[task.name] = result["log"]
            progress(f"[{(time.monotonic() - t0) / 60:5.1f} min] FAILED {task.name}; the end of its log:\n"
                     f"{result['log']}")

    def manifest() -> dict:
        variants: dict[str, list[int]] = {}
        for t in tasks:
            if t.name in done_keys:
                variants.setdefault(t.variant, []).append(t.seed)
        command = ["python", "-m", "dpmpbkit", "sweep", name, *[w for s in settings for w in ("-S", s)], "--seeds",
                   *map(str, seeds), *(["--stages", *stages] if stages else []),
                   *(["--report", *report] if report else [])]
        return {"command": shlex.join(command), "variants": variants,
                "report": list(report or old.get("report", [])), "stages": stages or [],
                "tasks": dict(sorted(done_keys.items()))}

    if todo:
        progress(f"sweep {name}: {len(todo)} of {len(tasks)} tasks with the {executor} executor")
        run = local_executor(jobs) if executor == "local" else ray_executor(jobs, address)
        _STOPPING.clear()
        try:
            run(run_task, [(str(root), str(work / name), t, stages, files, run_cache) for t in todo],
                lambda c, r: on_done(c[2], r), stop_tasks)
        except BaseException:  # interrupted: the tasks that finished are kept (their files and the manifest)
            write_json(manifest_path, manifest())
            progress(f"sweep {name} interrupted: {len(done_keys)} of {len(tasks)} tasks kept in {out_dir}")
            raise
    result = manifest()
    write_json(manifest_path, result)
    if failed:
        raise SweepFailed(f"sweep {name}: {len(failed)} of {len(tasks)} tasks failed ({', '.join(sorted(failed))}); "
                           f"the others' files are in {out_dir}")
    return result
