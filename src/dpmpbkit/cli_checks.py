"""What the command line checks before any work: the files it reads exist, the files it writes can be
written (a folder that exists, the suffix of what is written, no existing file unless told)."""

from __future__ import annotations

import os
from pathlib import Path


def existing(path: str | None, what: str) -> None:
    if path is not None and not Path(path).exists():
        raise FileNotFoundError(f"{what} {path} does not exist")


def writable(path: str | None, flag: str, overwrite: bool = True, suffix: str | None = None,
              overwrite_flag: str = "--force") -> None:
    """The folder of an output file exists and can be written, and the path is no folder (nor,
    unless ``overwrite``, an existing file) and ends in ``suffix`` (what is written there), checked
    before any work."""
    if path is None:
        return
    if Path(path).is_dir():
        raise ValueError(f"{flag} {path}: is a folder (name the file to write)")
    if suffix is not None and Path(path).suffix.lower() != suffix:
        raise ValueError(f"{flag} {path}: this writes a {suffix} file (name it so)")
    if not overwrite and Path(path).exists():
        raise ValueError(f"{flag} {path}: exists (pass {overwrite_flag} to overwrite it)")
    folder = Path(path).parent
    if not folder.is_dir() or not os.access(folder, os.W_OK):
        raise ValueError(f"{flag} {path}: cannot write there (the folder {folder} must exist and be writable)")
