"""Every write of a result file, atomic: a file is either complete or absent, never half-written.

JSON, CSV, ``.npz`` arrays, model files (torch) and figures (PNG) all go through
:func:`_write_atomically`: written to a temporary file beside the target, then moved
into place. Equal contents give equal bytes (no timestamps inside).
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path


class FileFormatError(ValueError):
    """An input file that is not what it should be (corrupt, truncated, another kind of file);
    the message names the file and why."""


class WriteFailed(RuntimeError):
    """An output file could not be written (a full disk, a file-size limit, ...); the message names
    the file, and nothing of it was left behind."""


def _write_failed(path, exc: Exception) -> WriteFailed:
    """The one-line error of a write to ``path`` that failed with ``exc``."""
    reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else "the write failed"
    return WriteFailed(f"cannot write {path}: {reason} (nothing was written; is the disk full?)")


_UMASK = os.umask(0)
os.umask(_UMASK)


def _write_atomically(path: str | Path, write, binary: bool = False) -> None:
    """Call ``write(file)`` on a temporary file beside ``path``, then move it into place."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=path.suffix + ".tmp")
    try:
        try:
            with os.fdopen(fd, "wb" if binary else "w", **({} if binary else {"newline": "", "encoding": "utf-8"})) as fh:
                write(fh)
        except OSError as exc:  # a full disk, a file-size limit: the writers of JSON, arrays and figures raise OSError
            raise _write_failed(path, exc) from None
        os.chmod(tmp, 0o666 & ~_UMASK)  # mkstemp makes it private; give it the mode a plain open() would
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def write_bytes(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    _write_atomically(path, lambda fh: fh.write(data), binary=True)


def write_text(path: str | Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically."""
    _write_atomically(path, lambda fh: fh.write(text))


def block_markers(name: str) -> tuple[str, str]:
    """The lines that open and close a generated block ``name`` inside a hand-written file."""
    return f"<!-- {name}:begin (generated; do not edit) -->", f"<!-- {name}:end -->"


def read_block(text: str, name: str) -> str | None:
    """The content of block ``name`` in ``text`` (None if it has none)."""
    begin, end = block_markers(name)
    if begin not in text or end not in text:
        return None
    return text.split(begin, 1)[1].split(end, 1)[0].strip("\n")


def write_block(path: str | Path, name: str, content: str) -> bool:
    """Replace the content of block ``name`` in the file ``path`` (atomically); False if it has none."""
    text = Path(path).read_text(encoding="utf-8")
    begin, end = block_markers(name)
    if read_block(text, name) is None:
        return False
    head, rest = text.split(begin, 1)
    write_text(path, f"{head}{begin}\n{content.strip()}\n{end}{rest.split(end, 1)[1]}")
    return True


def write_json(path: str | Path, obj) -> None:
    """Write ``obj`` as indented JSON to ``path`` atomically."""

    def write(fh):
        json.dump(obj, fh, indent=2, sort_keys=True)
        fh.write("\n")

    _write_atomically(path, write)


def write_csv(path: str | Path, rows: list[dict]) -> None:
    """Write rows (dicts with the same keys) as CSV atomically; floats with 6 significant digits."""
    import csv

    def write(fh):
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        for row in rows:
            writer.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in row.items()})

    _write_atomically(path, write)


def read_json(path: str | Path):
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{path} does not exist; run the stage that makes it first (dvc repro)")
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise FileFormatError(f"{path}: not a JSON file ({exc}); remake it with the stage that writes it") from None


def write_npz(path: str | Path, arrays: dict) -> None:
    """Write arrays as .npz atomically; equal arrays give equal bytes (no timestamps inside)."""
    import numpy as np

    _write_atomically(path, lambda fh: np.savez(fh, **arrays), binary=True)


def read_npz(path: str | Path, what: str, stage: str, required: tuple[str, ...] = ()) -> dict:
    """All arrays of an .npz (no pickled objects), or a clear error naming the file, or the DVC
    stage that makes it; ``required`` arrays must be there."""
    import zipfile

    import numpy as np

    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{what} {path} does not exist; run the {stage} stage first (dvc repro {stage})")
    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        raise FileFormatError(f"{path}: not a dpmpbkit {what} file ({_first_line(exc)})") from None
    missing = [k for k in required if k not in arrays]
    if missing:
        raise FileFormatError(f"{path}: not a dpmpbkit {what} file (no array {', '.join(missing)})")
    return arrays


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return (text[0] if text else type(exc).__name__)[:200]


def write_torch(path: str | Path, obj) -> None:
    """``torch.save(obj)`` to ``path`` atomically.

    torch names the archive inside the file after the file it writes to, so the
    temporary file is ``<name>.tmp`` in a fresh folder beside ``path``: the bytes do
    not depend on a random temporary name.
    """
    import shutil

    import torch

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    folder = tempfile.mkdtemp(dir=path.parent, prefix=".tmp-")
    try:
        tmp = os.path.join(folder, path.name + ".tmp")
        try:
            torch.save(obj, tmp)
        except (OSError, RuntimeError) as exc:  # a full disk: torch's zip writer raises a RuntimeError
            raise _write_failed(path, exc) from None
        os.replace(tmp, path)
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def read_torch(path: str | Path, what: str, stage: str):
    """The contents of a file written by :func:`write_torch`, loaded with ``weights_only=True``
    (plain tensors and built-in types only: a file cannot run code on load)."""
    import torch

    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{what} {path} does not exist; run the {stage} stage first (dvc repro {stage})")
    import zipfile

    try:  # torch.load does not check the archive's CRCs: a flipped byte would load and run
        with zipfile.ZipFile(path) as archive:
            damaged = archive.testzip()
    except (zipfile.BadZipFile, OSError) as exc:
        raise FileFormatError(f"{path}: not a dpmpbkit {what} ({_first_line(exc)})") from None
    if damaged is not None:
        raise FileFormatError(f"{path}: a damaged {what} (the CRC of {damaged} inside it does not match); "
                              f"remake it (dvc repro {stage})")
    try:
        return torch.load(path, weights_only=True)
    except Exception as exc:  # torch raises many kinds (unpickling, zip reader, weights_only refusals)
        raise FileFormatError(f"{path}: not a dpmpbkit {what} ({_first_line(exc)})") from None


FIGURE_DPI = 150  # every figure: at most PAGE_WIDTH_IN wide (a page's text width) at this resolution
PAGE_WIDTH_IN = 7.0


def write_figure(path: str | Path, fig, dpi: int = FIGURE_DPI) -> None:
    """Save a matplotlib figure as PNG atomically, without metadata that changes from run to run."""
    _write_atomically(path, lambda fh: fig.savefig(fh, format="png", dpi=dpi, metadata={"Software": None}),
                      binary=True)
