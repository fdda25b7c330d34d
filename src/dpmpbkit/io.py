"""Atomic writes: a result file is either complete or absent, never half-written."""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path


def write_json(path: str | Path, obj) -> None:
    """Write ``obj`` as indented JSON to ``path`` atomically."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".json.tmp")
    try:
        with os.fdopen(fd, "w") as fh:
            json.dump(obj, fh, indent=2, sort_keys=True)
            fh.write("\n")
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def read_json(path: str | Path):
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{path} does not exist; run the stage that makes it first (dvc repro)")
    return json.loads(path.read_text())


def write_npz(path: str | Path, arrays: dict) -> None:
    """Write arrays as .npz atomically; equal arrays give equal bytes (no timestamps inside)."""
    import numpy as np

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".npz.tmp")
    os.close(fd)
    try:
        with open(tmp, "wb") as fh:
            np.savez(fh, **arrays)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def read_npz(path: str | Path, what: str, stage: str) -> dict:
    """All arrays of an .npz, or a clear error naming the DVC stage that makes it."""
    import numpy as np

    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{what} {path} does not exist; run the {stage} stage first (dvc repro {stage})")
    with np.load(path) as z:
        return {k: z[k] for k in z.files}
