"""E9's body states as Ray tasks (generalisation.executor: ray): the same results, in the same
order, as the forked process pool's and as one process's; an unknown executor is refused."""

import dataclasses
import json

import numpy as np
import pytest
import torch

from conftest import PARAMS
from dpmpbkit.config import ModelParams
from dpmpbkit.parallel import ordered_map

pytestmark = pytest.mark.slow

SMALL = ModelParams(n_pb=2, encoder_units=(16,), lstm_units=8, lstm_layers=1, decoder_units=(16,))
RUNS = ("proposed", "ours", "ours_member1", "ours_member2")


@pytest.fixture(scope="module")
def model_dir(tmp_path_factory):
    """Untrained small models of every run E9's designs use (as if trained at three states), and E5's tuned PD."""
    from dpmpbkit.model import DPMPB, TrainedModel
    from dpmpbkit.robot import N_STATE, ROBOT_NAME, STATE_LABELS, BodyState

    folder = tmp_path_factory.mktemp("e9_models")
    states = [BodyState(sp, off, 0.0, PARAMS.collect.shoe) for sp, off in ((0.0, 0.0), (0.0, 2.5), (2.5, 0.0))]
    g = torch.Generator().manual_seed(0)
    s = torch.randn(50, N_STATE, generator=g) * 0.02 + torch.tensor([0.03] + [0.0] * (N_STATE - 1))
    u = torch.randn(50, 1, generator=g) * 0.01
    for k, run in enumerate(RUNS):
        torch.manual_seed(k)
        model = DPMPB(N_STATE, 1, SMALL)
        model.set_normalisation(s, u)
        model.eval()
        pb = np.array([[0.1, -0.2], [-0.3, 0.2], [0.2, 0.3]])
        TrainedModel(model, run, "proposed", True, pb, states, 0, PARAMS.train, {}, ROBOT_NAME,
                     PARAMS.robot.control_period_s, STATE_LABELS).save(folder / f"{run}.pt")
    (folder / "control_setup.json").write_text(json.dumps({"robot": "humanoid", "pd_tuned": {"kp": 0.5, "kd": 0.02}}))
    return folder


def e9(model_dir, executor: str, workers: int):
    from dpmpbkit.robot import humanoid_kind
    from dpmpbkit.stages import e9_generalisation

    g = dataclasses.replace(PARAMS.generalisation, spine_pitch_deg=(0.0,), ankle_offset_deg=(0.0, 1.0, 5.0),
                            trials=1, standing_steps=4, online_repeats=1, online_epochs={"ours": 1},
                            control_epochs={"ours": 1}, executor=executor, workers=workers,
                            designs={k: PARAMS.generalisation.designs[k] for k in ("paper", "ours_pd_fallback")})
    online = dataclasses.replace(PARAMS.online, n_thre=2)
    push = dataclasses.replace(PARAMS.push, steps=4, standing_steps=3)
    result = e9_generalisation.run(0, humanoid_kind(PARAMS.robot, PARAMS.shoes), PARAMS.collect, online,
                                   dataclasses.replace(PARAMS.control, n_epoch=1), push, g, model_dir,
                                   model_dir / "control_setup.json", progress=False)
    return json.dumps({"states": result.states, "summary": result.summary}, sort_keys=True)


def test_body_states_on_ray_equal_the_process_pools_and_one_process(model_dir):
    on_ray = e9(model_dir, "ray", 2)
    assert on_ray == e9(model_dir, "processes", 2) == e9(model_dir, "processes", 1)
    states = json.loads(on_ray)["states"]
    assert [s["offset_deg"] for s in states] == [0.0, 1.0, 5.0]  # in the grid's order
    assert {"none", "pd_tuned", "paper_online", "ours_pd_fallback_nearest"} <= set(states[0]["runs"])


def _square(context, job):
    return context["scale"] * job * job


def test_ordered_map_keeps_the_jobs_order_and_counts_results():
    seen = []
    assert ordered_map(_square, {"scale": 2}, [3, 1, 2], "processes", 2, seen.append) == [18, 2, 8]
    assert seen == [1, 2, 3]
    with pytest.raises(ValueError, match="executor 'threads'"):
        ordered_map(_square, {}, [1], "threads", 1)


def test_an_unknown_executor_is_a_params_error(params_dict, tmp_path):
    import yaml

    from dpmpbkit.config import load_params

    bad = json.loads(json.dumps(params_dict))
    bad["generalisation"]["executor"] = "threads"
    (tmp_path / "params.yaml").write_text(yaml.safe_dump(bad))
    with pytest.raises(ValueError, match="executor.*unknown executor 'threads'"):
        load_params(tmp_path / "params.yaml")
