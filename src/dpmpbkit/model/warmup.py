"""Compile the model's numba kernels ahead (``python -m dpmpbkit compile``, run by make)."""

from __future__ import annotations

import numpy as np

from .compiled_training import CompiledStep
from .dpmpb import DPMPB
from .engine import RolloutEngine
from .kernels import tanh32


def warm_up(model_params, n_state: int, n_step: int, n_batch: int) -> float:
    """Compile (or load from numba's disk cache) every kernel for a DPMPB of ``model_params``
    with ``n_state`` state values, for rollouts of ``n_step`` steps of 1 and ``n_batch - 1``
    candidates, and the compiled trainer's, so that no notebook or control loop waits on a compile. Returns the seconds taken."""
    import time

    t0 = time.perf_counter()
    model = DPMPB(n_state, 1, model_params)
    engine = RolloutEngine(model)
    rng = np.random.default_rng(0)
    hidden = engine.initial_hidden()
    p = np.zeros(model.n_pb)
    for batch in sorted({1, max(1, n_batch - 1)}):
        preds, _ = engine.rollout(rng.normal(size=n_state), hidden, rng.normal(size=(batch, n_step)), p)
        engine.vjp(0, np.ones_like(preds[0]))
    preds, _ = engine.sequence(rng.normal(size=(5, n_state)), rng.normal(size=5), p, hidden)
    engine.vjp_pb(np.ones_like(preds))
    tanh32(np.zeros(3, dtype=np.float32))
    trainer = CompiledStep(model, np.zeros((2, model.n_pb)), True, 1e-3, 1e-3, 0.0)  # the compiled trainer's kernels
    s, u, k = rng.normal(size=(2, 4, n_state)), rng.normal(size=(2, 4, 1)), np.arange(2)
    for steps in (0, 1):
        trainer.step(s, u, k, steps)
    trainer.holdout_mse(s, u, k)
    return time.perf_counter() - t0
