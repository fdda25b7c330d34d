"""bench train: the parts of one training step, and the work it does."""

import dataclasses

import numpy as np

from conftest import PARAMS, collect_with
from dpmpbkit.bench_train import bench_train_step, forward_macs, least_macs
from dpmpbkit.model.dpmpb import DPMPB


def test_the_multiply_adds_are_the_paper_sizes():
    # 29 inputs -> 200 -> 100 -> 30, two LSTM layers of 30, 30 -> 30 -> 100 -> 200 -> 26 (paper section II-A)
    fc = 29 * 200 + 200 * 100 + 100 * 30 + 30 * 30 + 30 * 100 + 100 * 200 + 200 * 26
    assert forward_macs(DPMPB(26, 1, PARAMS.model)) == fc + 2 * 4 * 30 * (30 + 30)
    # the least a step does: forward, every weight's gradient, every input gradient but the input layer's
    assert least_macs(DPMPB(26, 1, PARAMS.model)) == 3 * (fc + 2 * 4 * 30 * (30 + 30)) - 29 * 200


def test_each_part_of_a_step_is_timed_for_both_trainers_and_both_kinds_of_run():
    p = dataclasses.replace(PARAMS, collect=dataclasses.replace(PARAMS.collect, steps_per_state=40),
                            train=dataclasses.replace(PARAMS.train, holdout_block=4, sequence_length=8))
    r = bench_train_step(p, steps=3, data=collect_with(p, "proposed"))
    assert set(r["runs"]) == {"plain", "open_loop_6"}
    for by in r["runs"].values():
        for trainer in ("autograd", "compiled"):
            m = by[trainer]
            parts = [m["forward_ms"], m["backward_ms"], m["adamw_ms"]]
            assert all(x > 0 for x in parts[1:]) and m["step_ms"] > 0 and m["gflops"] > 0
            assert (parts[0] > 0) == (trainer == "autograd")  # compiled: forward and backward are one call
        assert by["speedup"] == by["autograd"]["step_ms"] / by["compiled"]["step_ms"]
    q = r["products"]
    assert q["plain_ms"] > 0 and q["speedup_bound"] == r["runs"]["plain"]["autograd"]["step_ms"] / q["plain_ms"]
    c = r["core"]  # the core's GEMM peak, and the fastest a plain step's least work could run at it
    assert c["gemm_gflops"] > 0 and c["speedup_bound"] == r["runs"]["plain"]["autograd"]["step_ms"] / c["least_plain_ms"]
    assert c["least_plain_ms"] < r["runs"]["plain"]["compiled"]["step_ms"]  # no trainer beats the bound
    assert c["target_over_peak"] == q["target_gflops"] / c["gemm_gflops"]
    assert c["blas_products_ms"] > 0 and c["blas_speedup_bound"] == r["runs"]["plain"]["autograd"]["step_ms"] / c[
        "blas_products_ms"]
