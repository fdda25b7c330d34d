"""The same bytes on any x86-64 machine with AVX2 and FMA (dpmpbkit.numerics): a few steps of the
compiled trainer at the paper's sizes and a few control steps, hashed, against the hashes this
project's results were made with. On this machine and on every other x86-64 host with AVX2 and
FMA the hashes are equal; a host or a library update that changes them changes the study's bytes.
On another architecture (arm64) the pin does not apply and this test is skipped: the verdicts are
promised there, not the bytes."""

import dataclasses
import hashlib
import platform

import numpy as np
import pytest
import torch

from conftest import PARAMS
from dpmpbkit import numerics
from dpmpbkit.control import GradientBalanceController
from dpmpbkit.data import Dataset
from dpmpbkit.model import DPMPB, train_dpmpb
from dpmpbkit.robot import N_STATE, STATE_LAYOUT, BodyState

pytestmark = pytest.mark.skipif(platform.machine().lower() not in ("x86_64", "amd64"),
                                reason="the bytes are promised on x86-64 with AVX2 and FMA only")

# made on the developers' machine (AMD EPYC, AVX-512) with the pin; every x86-64 AVX2 + FMA host must agree
TRAINED_SHA256 = "fd765bbdffd1657fe807cf67a2e3a43aa2e1c6b646f1c9835514641744bfd677"
COMMANDS_SHA256 = "2c34ce1df23b838c5abf2a7f6437cca3d3067ed509ff25f11df6b11b582b51eb"


def _digest(arrays) -> str:
    h = hashlib.sha256()
    for a in arrays:
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


def _data(steps=80, states=2):
    rng = np.random.default_rng(0)
    s = rng.normal(size=(steps * states, N_STATE)).cumsum(axis=0) * 0.01
    u = rng.uniform(-0.1, 0.1, size=(steps * states, 1))
    k = np.repeat(np.arange(states), steps)
    bodies = [BodyState(0.0, float(o), 0.0, "Hard-Bare") for o in range(states)]
    none = np.zeros(states, dtype=np.int64)
    return Dataset(s, u, k, k.copy(), bodies, none, none.copy(), "synthetic", 0.2, tuple(f"s{i}" for i in range(N_STATE)))


def _trained():
    torch.set_num_threads(1)
    tp = dataclasses.replace(PARAMS.train, trainer="compiled", epochs=2, batch_size=8, sequence_length=10,
                             window_stride=5, holdout_fraction=0.2, holdout_block=20)
    return train_dpmpb(_data(), PARAMS.model, tp, seed=5, progress=False)


def test_the_numerics_are_pinned_in_this_process():
    assert numerics.check() == []


def test_training_gives_the_committed_bytes():
    result = _trained()
    digest = _digest([w.detach().numpy() for w in result.model.state_dict().values()] + [result.pb])
    assert digest == TRAINED_SHA256


def test_control_gives_the_committed_bytes():
    result = _trained()
    controller = GradientBalanceController(result.model, result.pb[0], PARAMS.control, STATE_LAYOUT)
    s = _data().s
    controller.reset(s[0, :2])
    for t in range(3):
        controller.record(s[t], 0.0)
    commands = np.array([controller.act(s[t]) for t in range(3, 8)], dtype=np.float64)
    assert _digest([commands]) == COMMANDS_SHA256
