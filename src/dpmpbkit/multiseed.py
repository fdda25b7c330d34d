"""The whole pipeline over several seeds, through DVC's experiment queue, and the claims table.

``python -m dpmpbkit claims --seeds 0 1 2`` takes the workspace's own seed (params.yaml's
``seed``) from metrics/ (the last ``make repro``), queues one experiment for each other seed
(``dvc exp run --queue -n seed-<n> -S seed=<n>``), starts the queue, waits for it, reads each
experiment's metric files from its commit (found by ``dvc exp show --json``) and keeps them in
``metrics/seeds/seed-<n>/`` (committed, so any clone can rebuild the table: ``--no-run``).
It writes the claims table (mean ± spread over seeds) to ``metrics/claims.md``, and into the
README between its claims markers only when asked (``--update-readme``).
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

from .analysis.claims import evaluate_claims, read_metric_files, render_markdown, render_per_seed, render_verdicts
from .io import block_markers, write_block, write_json, write_text
from .names import METRIC_FILES

BEGIN, END = block_markers("claims")
SEEDS_DIR = Path("metrics/seeds")


def _dvc(*args: str, check: bool = True) -> str:
    out = subprocess.run([sys.executable, "-m", "dvc", *args], capture_output=True, text=True)
    if check and out.returncode != 0:
        raise RuntimeError(f"dvc {' '.join(args)} failed:\n{out.stdout[-2000:]}{out.stderr[-2000:]}")
    return out.stdout


def stage_metric_files(stages: list[str], dvc_yaml: str | Path = "dvc.yaml") -> list[str]:
    """The claims' metric files (names of ``METRIC_FILES``) that ``stages`` of dvc.yaml write."""
    import yaml

    defined = yaml.safe_load(Path(dvc_yaml).read_text(encoding="utf-8"))["stages"]
    files = []
    for stage in stages:
        if stage not in defined:
            raise ValueError(f"--stages {stage}: no such stage in {dvc_yaml} (a plain stage, not a foreach one)")
        for out in defined[stage].get("metrics", []):
            path = next(iter(out)) if isinstance(out, dict) else out
            name = Path(path).stem
            if name in METRIC_FILES:
                files.append(name)
    if not files:
        raise ValueError(f"--stages {' '.join(stages)}: none of them writes a metric file the claims read")
    return files


def queue_seeds(seeds: list[int], jobs: int = 1, poll_s: float = 20.0, timeout_s: float = 4 * 3600,
                stages: list[str] | None = None) -> None:
    """Queue and run the pipeline (or only ``stages`` and what they need) once per seed;
    returns when the queue is empty."""
    for seed in seeds:
        _dvc("exp", "run", "--queue", "-n", f"seed-{seed}", "-S", f"seed={seed}", *(stages or []))
    # The queue's workers outlive `dvc queue start` and would hold a captured pipe open
    # until the queue is empty: give them no pipe.
    subprocess.run([sys.executable, "-m", "dvc", "queue", "start", "-j", str(jobs)], check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    start = time.monotonic()
    while True:
        status = _dvc("queue", "status", check=False)
        busy = [line for line in status.splitlines() if " Queued" in line or " Running" in line]
        if not busy:
            break
        if time.monotonic() - start > timeout_s:
            raise RuntimeError(f"the experiment queue did not finish within {timeout_s:.0f} s:\n{status}")
        print(f"[{time.monotonic() - start:6.0f} s] {len(busy)} experiment(s) queued or running", flush=True)
        time.sleep(poll_s)
    failed = [line for line in _dvc("queue", "status", check=False).splitlines() if " Failed" in line]
    if failed:
        print("some experiments failed (see `dvc queue logs <task>`):\n" + "\n".join(failed), file=sys.stderr)


def sweep_seeds(seeds: list[int], executor: str, jobs: int, address: str | None = None,
                stages: list[str] | None = None, files: list[str] | None = None) -> dict[int, dict]:
    """The pipeline (or ``stages`` and what they need) once per seed as a sweep (:mod:`dpmpbkit.sweep`:
    the local executor or Ray), each in its own working copy; returns each seed's metric files (all,
    or ``files``). The copies and their results stay under .dvc/tmp/ (a seed unchanged is not run again)."""
    from .sweep import sweep

    out = Path(".dvc/tmp/claims")
    sweep("seeds", [], seeds, stages=stages, executor=executor, jobs=jobs, address=address, ablations_dir=out)
    return {seed: {name: content for name, content in read_metric_files(out / "seeds" / "base" / f"seed-{seed}").items()
                   if files is None or name in files} for seed in seeds}


def _walk(node):
    if isinstance(node, dict):
        yield node
        for v in node.values():
            yield from _walk(v)
    elif isinstance(node, list):
        for v in node:
            yield from _walk(v)


def metric_files_at(rev: str, root: str | Path = ".", files: list[str] | None = None) -> dict:
    """The metric files (``METRIC_FILES``, or ``files``) as committed in ``rev``, whole: ``dvc exp
    show`` leaves out list-valued metrics (online.json's p, for one)."""
    run = {}
    for name in files or METRIC_FILES:
        out = subprocess.run(["git", "show", f"{rev}:metrics/{name}.json"], cwd=root, capture_output=True, text=True)
        if out.returncode == 0:
            run[name] = json.loads(out.stdout)
    return run


def gather_experiments(seeds: list[int], files: list[str] | None = None) -> dict[int, dict]:
    """Metric files (all, or ``files``) of the experiments named seed-<n> (found by ``dvc exp
    show --json``), read from each experiment's commit."""
    shown = json.loads(_dvc("exp", "show", "--json", "--no-fetch") or "[]")
    found = {}
    for node in _walk(shown):
        name = node.get("name")
        if isinstance(name, str) and name.startswith("seed-") and isinstance(node.get("rev"), str):  # a commit
            try:
                seed = int(name[len("seed-"):])
            except ValueError:
                continue
            if seed in seeds and seed not in found:
                found[seed] = metric_files_at(node["rev"], files=files)
    return found


def workspace_metrics(root: str | Path = ".") -> dict:
    """The metric files of the workspace (the last `make repro`): ``<root>/metrics/<name>.json``."""
    return read_metric_files(Path(root) / "metrics")


def save_seed_metrics(seed: int, run: dict, seeds_dir: str | Path = SEEDS_DIR) -> None:
    """Keep one seed's metric files as ``<seeds_dir>/seed-<n>/<name>.json``."""
    for name, content in run.items():
        write_json(Path(seeds_dir) / f"seed-{seed}" / f"{name}.json", content)


def load_seed_metrics(seeds: list[int], seeds_dir: str | Path = SEEDS_DIR) -> dict[int, dict]:
    """The kept metric files of ``seeds`` (those found), seed -> {name: content}."""
    found = {}
    for seed in seeds:
        folder = Path(seeds_dir) / f"seed-{seed}"
        if folder.is_dir():
            found[seed] = read_metric_files(folder)
    return found


def write_claims(runs: dict[int, dict], wrong_pb_states_deg, table_path: str | Path = "metrics/claims.md",
                 readme: str | Path | None = None) -> str:
    """Render the claims table for ``runs`` (seed -> metric files), write it to ``table_path`` and,
    when ``readme`` is given, into its claims block;
    ``wrong_pb_states_deg`` are E6's states (params.yaml's push.wrong_pb_states_deg)."""
    seeds = sorted(runs)
    text = render_markdown(evaluate_claims([runs[s] for s in seeds], wrong_pb_states_deg), seeds)
    if len(seeds) > 1:
        text += "\n" + render_per_seed([runs[s] for s in seeds], seeds, wrong_pb_states_deg)
    write_text(table_path, text)
    if readme is not None and Path(readme).exists():
        write_block(readme, "claims", render_verdicts(evaluate_claims([runs[s] for s in seeds], wrong_pb_states_deg),
                                                      seeds))
    return text
