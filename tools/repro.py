#!/usr/bin/env python3
"""`dvc repro` of the whole study on every core: tools/repro.py [--jobs N].

DVC runs one stage at a time. Here each stage is its own `dvc repro --single-item` as soon
as the stages it depends on are done, at most N at a time (a stage running K worker
processes, E9's `generalisation.workers` and E11's, counts as K, and starts only when K cores
are free), the ready stage with the longest chain of work after it first. DVC releases its repo lock while a stage's command runs (what its own
parallel stage execution relies on); --wait-for-lock makes each process wait while another
writes dvc.lock. Stages share no output, so the results are those of a plain `dvc repro`.
A last plain `dvc repro` checks that nothing is out of date.

Each stage's output goes to .dvc/tmp/repro/<stage>.log (shown when it fails); the wall
time of each stage is kept in .dvc/tmp/repro/seconds.json and orders the next run (the
seconds below when none is kept). --jobs 1 runs the stages one at a time. --record: after
a run of every stage, their wall times, the run's and the CPU go into
metrics/pipeline_times.json (committed; the report's Performance table reads it).

Before any stage runs, params.yaml is checked (`python -m dpmpbkit check-params`) and every
source notebook is read: a bad value stops here, with one line and status 2, while every
output is still in place. DVC deletes a stage's outputs before it runs the stage; they are copied aside first, and
when the stage fails they are put back as they were in the work tree (this run's files, not
the committed ones), and a line says so.
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

LOGS = Path(".dvc/tmp/repro")
# Wall seconds of a stage on a 2-core machine of this project's class: they only order the
# stages (longest chain first), never change a result. Stages not named here: DEFAULT_S.
ESTIMATE_S = {"rate_model@15hz": 140, "rate_model@15hz_candidate1": 140,
              "train@ours": 110, "train@ours_member1": 110, "train@ours_member2": 110, "train@shoes": 80,
              "generalisation": 420, "myoleg_generalisation": 330, "control_rate": 200, "push": 60}
DEFAULT_S = 40


def preflight() -> str | None:
    """What stops the run before any stage starts: a params.yaml that does not validate, a
    source notebook that cannot be read. None when all is well."""
    out = subprocess.run([sys.executable, "-m", "dpmpbkit", "check-params"], capture_output=True, text=True)
    if out.returncode != 0:
        return (out.stderr.strip().splitlines() or [f"check-params exited {out.returncode}"])[-1]
    import nbformat

    for notebook in sorted(Path("notebooks").glob("*.ipynb")):
        try:
            nbformat.validate(nbformat.read(notebook, as_version=4))
        except Exception as exc:  # noqa: BLE001 (JSON, schema or I/O: each is "cannot be read")
            return f"error: {notebook}: not a readable notebook ({str(exc).strip().splitlines()[0][:200]})"
    return None


def stage_outputs(stage: str) -> list[str]:
    """The output paths of ``stage`` (outs, metrics and plots) as dvc.lock records them (none before its first run)."""
    import yaml

    lock = Path("dvc.lock")
    entry = (yaml.safe_load(lock.read_text(encoding="utf-8")) or {}).get("stages", {}).get(stage) if lock.exists() else None
    return [out["path"] for out in (entry or {}).get("outs", [])]


def keep_outputs(stage: str) -> None:
    """Copy what ``stage``'s outputs are in the work tree now (DVC deletes them before it runs the
    stage) to .dvc/tmp/repro/before/<stage>/, for :func:`restore`."""
    kept = LOGS / "before" / stage
    shutil.rmtree(kept, ignore_errors=True)
    for path in map(Path, stage_outputs(stage)):
        if path.is_dir():
            shutil.copytree(path, kept / path, symlinks=True)
        elif path.exists():
            (kept / path).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(path, kept / path)


def restore(stage: str) -> str:
    """Put back the outputs that ``stage`` had in the work tree before it ran and failed (as
    :func:`keep_outputs` copied them: this run's, not the committed ones); an output that was not
    there before is removed. Returns what was done, in words."""
    kept = LOGS / "before" / stage
    paths = stage_outputs(stage)
    if not paths or not kept.is_dir():
        return f"{stage} has no earlier outputs to put back (its first run)"
    back, removed = 0, 0
    for path in map(Path, paths):
        if path.is_dir():
            shutil.rmtree(path)
        elif path.exists():
            path.unlink()
        if (kept / path).is_dir():
            shutil.copytree(kept / path, path, symlinks=True)
        elif (kept / path).exists():
            path.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(kept / path, path)
        else:
            removed += 1
            continue
        back += 1
    shutil.rmtree(kept, ignore_errors=True)
    return (f"put back the outputs {stage} had before it ran ({back} path(s)"
            + (f"; {removed} it had not made before removed" if removed else "") + ")")


def dvc(*args: str) -> str:
    return subprocess.run(["dvc", *args], check=True, capture_output=True, text=True).stdout


def stage_graph() -> tuple[list[str], dict[str, set[str]]]:
    """Every stage, and the stages each one depends on (from `dvc dag --dot`)."""
    dot = dvc("dag", "--dot")
    edges = re.findall(r'"([^"]+)" -> "([^"]+)"', dot)
    nodes = set(re.findall(r'^"([^"]+)";$', dot, re.M)) | {n for e in edges for n in e}
    needs = {n: set() for n in nodes}
    for a, b in edges:
        needs[b].add(a)
    return sorted(nodes), needs


def changed_stages(nodes: list[str], needs: dict[str, set[str]]) -> set[str]:
    """The stages `dvc status` reports, and every stage downstream of one."""
    status = json.loads(dvc("status", "--json") or "{}")
    todo = {n for n in nodes if n in status}
    grown = True
    while grown:
        new = {n for n in nodes if n not in todo and needs[n] & todo}
        todo |= new
        grown = bool(new)
    return todo


# Stages that run a pool of worker processes (E9 and E11's E9): the params.yaml key of its size.
WORKERS_KEY = {"generalisation": ("generalisation", "workers"),
               "myoleg_generalisation": ("myoleg_study", "generalisation", "workers")}


def cores_of(stage: str, params: dict | None = None) -> int:
    """The worker processes of a stage of WORKERS_KEY (its key in params.yaml); every other stage one."""
    if stage not in WORKERS_KEY:
        return 1
    if params is None:
        import yaml

        params = yaml.safe_load(Path("params.yaml").read_text(encoding="utf-8"))
    for key in WORKERS_KEY[stage]:
        params = params[key]
    return int(params)


def next_stage(ready: list[str], busy: int, jobs: int, cores: dict[str, int]) -> str | None:
    """The stage to start now: the first ready one (in priority order) once its cores are free
    (a stage wider than the machine: once it is idle); None while it waits, so that a wide stage
    is not starved by narrow ones after it."""
    if ready and busy + min(cores[ready[0]], jobs) <= jobs:
        return ready[0]
    return None


def schedule(waiting: list[str], needs: dict[str, set[str]], done: set[str], jobs: int,
             seconds: dict[str, float], t0: float) -> list[str]:
    """Run the stages of ``waiting`` (in priority order): start the first ready one whenever its
    cores are free (:func:`next_stage`). After a failure nothing new starts and the running
    ones are let finish. Returns the failed stages; ``seconds`` gets each stage's wall time."""
    running: dict[str, tuple[subprocess.Popen, float, int]] = {}
    failed: list[str] = []
    import yaml

    params = yaml.safe_load(Path("params.yaml").read_text(encoding="utf-8"))
    cores = {n: cores_of(n, params) for n in waiting}

    def stamp() -> str:
        return f"[{(time.monotonic() - t0) / 60:5.1f} min]"

    try:
        while (waiting and not failed) or running:
            busy = sum(width for _, _, width in running.values())
            stage = next_stage([n for n in waiting if needs[n] <= done], busy, jobs, cores)
            if stage is not None and not failed:
                waiting.remove(stage)
                keep_outputs(stage)
                with open(LOGS / f"{stage}.log", "w", encoding="utf-8") as log:
                    proc = subprocess.Popen(["dvc", "--wait-for-lock", "repro", "--single-item", stage],
                                            stdout=log, stderr=subprocess.STDOUT)
                running[stage] = (proc, time.monotonic(), cores[stage])
                print(f"{stamp()} start  {stage}", flush=True)
                continue
            time.sleep(0.5)
            for stage, (proc, start, _) in list(running.items()):
                if proc.poll() is None:
                    continue
                del running[stage]
                took = time.monotonic() - start
                if proc.returncode == 0:
                    done.add(stage)
                    shutil.rmtree(LOGS / "before" / stage, ignore_errors=True)  # the copy kept for a failure
                    if "didn't change, skipping" in (LOGS / f"{stage}.log").read_text(encoding="utf-8"):
                        print(f"{stamp()} up to date {stage}", flush=True)
                        continue
                    seconds[stage] = round(took, 1)
                    print(f"{stamp()} done   {stage} ({took:.0f} s)", flush=True)
                else:
                    failed.append(stage)
                    print(f"{stamp()} FAILED {stage} (exit {proc.returncode}); the end of its log:", flush=True)
                    print((LOGS / f"{stage}.log").read_text(encoding="utf-8")[-6000:], flush=True)
                    print(f"{stamp()} {restore(stage)}", flush=True)
    except KeyboardInterrupt:
        for proc, _, _ in running.values():
            proc.terminate()  # its stage's runner sees DVC go and stops papermill and the kernel
        for stage, (proc, _, _) in running.items():
            proc.wait()
            print(f"{stamp()} interrupted {stage}; {restore(stage)}", flush=True)
        raise
    return failed


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=2, help="cores to use (1: one stage at a time)")
    parser.add_argument("--record", action="store_true",
                        help="after a run of every stage, write their times into metrics/pipeline_times.json")
    parser.add_argument("--record-tests", action="store_true",
                        help="only copy the last whole passing test run's time into metrics/pipeline_times.json")
    args = parser.parse_args()
    jobs = args.jobs
    if args.record_tests:
        return record_test_time()
    if jobs < 1:
        print(f"repro.py: --jobs must be >= 1, got {jobs}", file=sys.stderr)
        return 2
    problem = preflight()
    if problem:
        print(f"{problem} (nothing was run; every output is as it was)", file=sys.stderr)
        return 2

    nodes, needs = stage_graph()
    todo = changed_stages(nodes, needs)
    LOGS.mkdir(parents=True, exist_ok=True)
    kept = LOGS / "seconds.json"
    seconds = {**ESTIMATE_S, **(json.loads(kept.read_text(encoding="utf-8")) if kept.exists() else {})}
    after: dict[str, float] = {}  # the longest chain of work from a stage's start to the end

    def chain(n: str) -> float:
        if n not in after:
            later = [chain(m) for m in nodes if n in needs[m]]
            after[n] = seconds.get(n, DEFAULT_S) + max(later, default=0.0)
        return after[n]

    waiting = sorted(todo, key=lambda n: (-chain(n), n))
    t0 = time.monotonic()
    print(f"dvc repro of {len(todo)} of {len(nodes)} stages on {jobs} cores (logs: {LOGS}/<stage>.log)", flush=True)
    failed = schedule(waiting, needs, set(nodes) - todo, jobs, seconds, t0)
    kept.write_text(json.dumps(seconds, indent=1, sort_keys=True) + "\n", encoding="utf-8")
    if failed:
        print(f"dvc repro failed at {', '.join(failed)}; not started: {', '.join(waiting) or 'none'}", file=sys.stderr)
        return 1
    wall = time.monotonic() - t0
    print(f"all stages done in {wall / 60:.1f} min; checking that nothing is out of date", flush=True)
    if args.record:
        record_times(todo, nodes, seconds, wall, jobs)
    return subprocess.run(["dvc", "repro"]).returncode


def record_test_time() -> int:
    """The last whole, passing pytest run (tests/conftest.py writes it) into metrics/pipeline_times.json
    and the README's run-times block; the report stage then renders it (dvc repro)."""
    from dpmpbkit.io import read_json, write_block, write_json
    from dpmpbkit.stages.report import run_times_text

    tests, times = LOGS.parent / "test_seconds.json", Path("metrics/pipeline_times.json")
    if not tests.exists() or not times.exists():
        print(f"repro.py: needs {tests} (a whole passing `make test`) and {times} (`--record`)", file=sys.stderr)
        return 2
    write_json(times, {**read_json(times), **json.loads(tests.read_text(encoding="utf-8"))})
    write_block("README.md", "run-times", run_times_text(Path("metrics")))
    print(f"the test run's time recorded in {times} and README.md; `dvc repro` renders the report again", flush=True)
    return 0


def record_times(todo: set[str], nodes: list[str], seconds: dict[str, float], wall: float, jobs: int) -> None:
    """metrics/pipeline_times.json from a run of every stage (else nothing is recorded)."""
    if todo != set(nodes):
        print(f"--record: {len(todo)} of {len(nodes)} stages ran; times are recorded only for a run of all of them "
              "(dvc repro -f, or a fresh clone)", flush=True)
        return
    from dpmpbkit.io import write_block, write_json
    from dpmpbkit.machine import cpu_model
    from dpmpbkit.stages.report import run_times_text

    record = {"cpu": cpu_model(), "jobs": jobs, "wall_s": round(wall, 1),
              "stages_s": {n: seconds[n] for n in sorted(nodes)},
              # the stages with a worker pool of more than one process; every other stage runs on one core
              "stage_cores": {n: c for n in sorted(WORKERS_KEY) if n in nodes and (c := cores_of(n)) > 1}}
    tests = LOGS.parent / "test_seconds.json"  # pytest's last whole run (tests/conftest.py)
    if tests.exists():
        record.update({k: v for k, v in json.loads(tests.read_text(encoding="utf-8")).items() if k in ("test_s", "tests")})
    write_json("metrics/pipeline_times.json", record)
    write_block("README.md", "run-times", run_times_text(Path("metrics")))
    print("stage times recorded in metrics/pipeline_times.json and README.md", flush=True)


if __name__ == "__main__":
    sys.exit(main())
