#!/usr/bin/env python3
"""What the compiled trainer changed in every training run's held-out error:
tools/trainer_change.py --rev REV [--out metrics/trainer_change.json].

Compares the work tree's training results (a run of the pipeline with ``train.trainer:
compiled``) against those committed at REV (the last run with PyTorch's autograd trainer):
for every training run its last epoch's held-out MSE (metrics/curves/*.csv: teacher forced,
on the held-out windows) and, where the pipeline writes them (metrics/train.json,
metrics/myoleg_train.json), the held-out 1-step and 6-step MSE of ``evaluate``. Issue 34's
target: each within 2 % of the autograd trainer's, or lower.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import subprocess
import sys
from pathlib import Path

LIMIT = 0.02  # a held-out error may be at most this much (relative) above the autograd trainer's


def _show(rev: str, path: str) -> str | None:
    out = subprocess.run(["git", "show", f"{rev}:{path}"], capture_output=True, text=True)
    return out.stdout if out.returncode == 0 else None


def _last_holdout(text: str) -> float:
    rows = list(csv.DictReader(io.StringIO(text)))
    return float(rows[-1]["holdout_mse"])


def compare(rev: str) -> dict:
    runs: dict[str, dict] = {}

    def entry(run: str, key: str, old: float, new: float) -> None:
        runs.setdefault(run, {})[key] = {"autograd": old, "compiled": new, "relative_change": (new - old) / old}

    for path in sorted(Path("metrics/curves").glob("*.csv")):
        old = _show(rev, str(path))
        if old is not None:
            entry(path.stem.replace("train_", "", 1), "holdout_mse_last_epoch", _last_holdout(old),
                  _last_holdout(path.read_text(encoding="utf-8")))
    for name, prefix in (("metrics/train.json", ""), ("metrics/myoleg_train.json", "myoleg_")):
        old = _show(rev, name)
        if old is None or not Path(name).exists():
            continue
        old, new = json.loads(old), json.loads(Path(name).read_text(encoding="utf-8"))
        for run, values in new.items():
            for key in ("mse_1step", "mse_6step"):
                if key in values and key in old.get(run, {}):
                    entry(prefix + run, key, old[run][key], values[key])
    changes = [v["relative_change"] for r in runs.values() for v in r.values()]
    worse = [f"{run}.{key}" for run, r in runs.items() for key, v in r.items() if v["relative_change"] > LIMIT]
    return {"rev": rev, "limit_relative": LIMIT, "runs": runs, "values": len(changes),
            "largest_increase": max(changes), "largest_decrease": min(changes),
            "mean_abs_change": sum(abs(c) for c in changes) / len(changes), "above_limit": worse}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rev", required=True, help="the commit whose results the autograd trainer made")
    ap.add_argument("--out", default="metrics/trainer_change.json")
    args = ap.parse_args()
    if subprocess.run(["git", "rev-parse", "--verify", "--quiet", args.rev], capture_output=True).returncode:
        print(f"error: --rev {args.rev}: not a commit of this repository", file=sys.stderr)
        return 2
    result = compare(args.rev)
    Path(args.out).write_text(json.dumps(result, indent=1) + "\n", encoding="utf-8")
    for run, r in result["runs"].items():
        print(f"{run:<22} " + ", ".join(f"{k} {v['autograd']:.4f} -> {v['compiled']:.4f} ({v['relative_change']:+.2%})"
                                       for k, v in r.items()))
    print(f"{result['values']} values; largest increase {result['largest_increase']:+.2%}, largest decrease "
          f"{result['largest_decrease']:+.2%}; above the {LIMIT:.0%} limit: {result['above_limit'] or 'none'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
