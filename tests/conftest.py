import os
from pathlib import Path

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="session")
def params():
    from dpmpbkit.config import load_params

    return load_params(ROOT / "params.yaml")


@pytest.fixture(scope="session")
def params_dict():
    import yaml

    return yaml.safe_load((ROOT / "params.yaml").read_text())
