"""One source for the names of runs and keys in the metric files.

Every run name of E5-E7 and every key of the online and shoe metrics is built here,
from params.yaml's values, and nowhere else: stages write under these names; claims,
plots and tests read them back through the same functions.
"""

from __future__ import annotations

BASELINE_RUNS = ("none", "pd1", "pd2", "pd_tuned")  # E5's controllers without a model

FILE_PREFIX = {"humanoid": "", "myoleg": "myoleg_"}  # a robot's metric files: metrics/<prefix><name>.json


def metric_file(name: str, robot: str = "humanoid") -> str:
    """The stem of a metric file of ``robot``, e.g. "control" (ours) or "myoleg_control" (MyoLeg, E11)."""
    return FILE_PREFIX[robot] + name


# the metric files the claims are read from: ours (E1-E10), then MyoLeg's (E11)
CLAIM_METRICS = {"humanoid": ("collect", "train", "pb", "online", "control", "shoes", "generalisation", "control_rate"),
                 "myoleg": ("collect", "pb", "online", "control", "generalisation")}
METRIC_FILES = tuple(metric_file(name, robot) for robot, names in CLAIM_METRICS.items() for name in names)


def state_key(spine_deg: float, offset_deg: float) -> str:
    """Key of a (spine, offset) body state in metrics/online.json, e.g. "-5_0.5"."""
    return f"{spine_deg:g}_{offset_deg:g}"


def wrong_pb_run(spine_deg: float, offset_deg: float) -> str:
    """E6: the Proposed model with the p online adaptation reaches at (spine, offset),
    e.g. "proposed_pb_m5_m0.5" for (-5, -0.5)."""
    return f"proposed_pb_{spine_deg:g}_{offset_deg:g}".replace("-", "m")


def wrong_pb_state(run: str) -> tuple[float, float]:
    """The (spine, offset) of an E6 run name (the inverse of :func:`wrong_pb_run`)."""
    spine, offset = run.removeprefix("proposed_pb_").split("_")
    return float(spine.replace("m", "-")), float(offset.replace("m", "-"))


def cost_variant_run(c_f: float, c_u: float) -> str:
    """E7: the Proposed model with loss weights (C_f, C_u), e.g. "proposed_cf0_cu3"."""
    return f"proposed_cf{c_f:g}_cu{c_u:g}"


def shoe_state_key(name: str) -> str:
    """Key of an E8 state "<shoe>/<posture>" in metrics/shoes.json, e.g. "Hard-White_Z"."""
    return name.replace("/", "_")


def push_run_groups(methods, push) -> dict[str, list[str]]:
    """The runs of each push experiment (E5, E6, E7) for collection ``methods`` and the
    push section of params.yaml."""
    return {
        "E5": [*methods, *BASELINE_RUNS],
        "E6": ["proposed", *(wrong_pb_run(*s) for s in push.wrong_pb_states_deg)],
        "E7": [cost_variant_run(c_f, c_u) for c_f, c_u in push.cost_variants],
    }


def rate_name(period_s: float) -> str:
    """E10: the name of a control rate, its frequency rounded to whole hertz, e.g. "100hz" for 0.01 s."""
    return f"{round(1.0 / period_s)}hz"


def rate_model_run(period_s: float, candidate: int = 0) -> str:
    """E10: a Proposed model trained at a control rate, e.g. "rate_15hz" (data/models/rate_15hz.pt), and its
    other candidates (``control_rate.model_candidates``, other training seeds), e.g. "rate_15hz_candidate1"."""
    return f"rate_{rate_name(period_s)}" + (f"_candidate{candidate}" if candidate else "")


def replanned_run(model_period_s: float) -> str:
    """E10: DPMPB through the model of a slower rate (its step), re-planned every period, e.g. "dpmpb_15hz_model"."""
    return f"dpmpb_{rate_name(model_period_s)}_model"

