"""How the command line builds a controller: from its flags (``controller_factory``) or as one
of the study's designs (``design_factory``, :mod:`dpmpbkit.controllers`), with a notice
before the numba kernels compile on their first use."""

from __future__ import annotations

import os
import sys
from pathlib import Path


def compile_notice() -> str | None:
    """A line to print before the first use of the numba kernels (model and controller) on this
    installation, when they are not in numba's disk cache yet (else None)."""
    import importlib.util

    cache_dir = os.environ.get("NUMBA_CACHE_DIR")
    for module in ("dpmpbkit.model.kernels", "dpmpbkit.control.loss"):
        source = Path(importlib.util.find_spec(module).origin)
        folders = [source.parent / "__pycache__"] + ([Path(cache_dir)] if cache_dir else [])
        if not any(any(f.glob(f"{source.stem}.*.nbi")) for f in folders if f.is_dir()):
            return ("compiling dpmpbkit's numba kernels on their first use here (about 20 s, once; "
                    "`python -m dpmpbkit compile` does it ahead, as make does)")
    return None


def controller_factory(p, kind: str, body, kp=None, kd=None, model_path=None, pb_state_deg=None,
                       pb_online: bool = False, control=None, seed: int = 0, pb_prior: float | None = None,
                       study=None):
    """A controller factory by name, as the command line builds it: ``none``, ``pd`` or ``dpmpb``.

    ``dpmpb`` needs ``model_path`` (a model file, or a list of them: their ensemble) and
    either ``pb_state_deg`` (the trained p of that (spine, offset) with ``body``'s elbow and
    shoe; an error if the model did not train that body state) or ``pb_online`` (p
    adapted online from 0 in ``body`` first, as in E4; each member's own, on the same samples;
    with ``pb_prior`` > 0, under a Gaussian prior of that weight on the trained p).
    ``study`` (:func:`dpmpbkit.study.study_of`): the robot and its sections; default our humanoid.
    Returns (factory, info) where info says what was used.
    """
    from .control import HoldController, PDController, balance_controller_factory
    from .loops import adapt_online
    from .model import TrainedModel, trained_online_adapter
    from .robot import BodyState
    from .study import study_of

    study = study_of("humanoid", p) if study is None else study
    plant = study.plant

    if kind == "none":
        return HoldController, {"controller": "none"}
    if kind == "pd":
        if kp is None or kd is None:
            raise ValueError("a pd controller needs both --kp and --kd")
        period = plant.control_period_s
        return (lambda: PDController(kp, kd, period)), {"controller": "pd", "kp": kp, "kd": kd}
    if kind != "dpmpb":
        raise ValueError(f"unknown controller {kind!r}; choose none, pd or dpmpb")
    if not model_path:
        raise ValueError("a dpmpb controller needs a model file (--model data/models/proposed.pt)")
    if (pb_state_deg is None) == (not pb_online):
        raise ValueError("a dpmpb controller needs exactly one of --pb-state SPINE,OFFSET or --pb-online")
    if pb_prior is not None and not pb_online:
        raise ValueError(f"--pb-prior {pb_prior}: a prior on online p needs --pb-online")
    if pb_prior is not None and pb_prior < 0:
        raise ValueError(f"--pb-prior {pb_prior}: must be >= 0 (0: the paper's online p)")
    paths = [model_path] if isinstance(model_path, (str, Path)) else list(model_path)
    trained = [TrainedModel.load(path, plant.name, plant.control_period_s) for path in paths]
    if not pb_online:
        pb_body = BodyState(float(pb_state_deg[0]), float(pb_state_deg[1]), body.elbow_pitch_deg, body.shoe)
        pbs, source = [t.pb_of(pb_body) for t in trained], f"trained p of {pb_body.label}"
    control = p.control if control is None else control
    models = [t.model for t in trained]
    balance_controller_factory(models, [t.pb[0] for t in trained], control)()  # an ensemble's data checked first
    notice = compile_notice()  # the inputs are good: what follows compiles the kernels if they are not cached
    if notice:
        print(notice, file=sys.stderr, flush=True)
    if pb_online:
        adapter = trained_online_adapter(trained, p.online, pb_prior or 0.0)
        path, _, falls = adapt_online(adapter, body, seed, p.online.control_steps, plant, study.collect)
        pbs, source = path[-1].reshape(len(trained), -1), f"online in {body.name} ({falls} falls while adapting)"
    factory = balance_controller_factory(models, pbs, control)
    one = len(trained) == 1
    info = {"controller": "dpmpb", "model": str(paths[0]) if one else [str(x) for x in paths],
            "pb": [float(x) for x in pbs[0]] if one else [[float(x) for x in pb] for pb in pbs], "pb_source": source,
            **({"pb_prior": pb_prior or 0.0} if pb_online else {}),
            "c_f": control.c_f, "c_l": control.c_l, "c_u": control.c_u}
    return factory, info


def design_factory(p, name: str, body, model_dir: str | Path, control_setup_path: str | Path, seed: int, study=None):
    """The study's design ``name`` (:func:`dpmpbkit.controllers.load`) in ``body`` on ``study``'s
    robot (default our humanoid): a learned design adapts p online there first, as E9 does.
    Returns (factory, info)."""
    from types import SimpleNamespace

    from . import controllers

    if study is not None and study.plant.name != "humanoid":  # the sections E9 builds a design from, this robot's
        p = SimpleNamespace(seed=p.seed, collect=study.collect, online=p.online, control=p.control, push=study.push,
                            generalisation=study.generalisation)
    if name not in controllers.names(p):
        raise ValueError(f"--design {name}: unknown design; choose one of {', '.join(controllers.names(p))}")
    design = controllers.load(name, p, model_dir, control_setup_path, plant=None if study is None else study.plant)
    if design.learned:
        notice = compile_notice()
        if notice:
            print(notice, file=sys.stderr, flush=True)
    info = {"controller": "design", "design": name}
    if design.pd_gains is not None:
        info.update(kp=design.pd_gains[0], kd=design.pd_gains[1])
    if design.learned:
        info.update(models=list(design.runs), gate=design.pulse is not None,
                    fallback=None if design.fallback is None else design.fallback.name,
                    control_epochs=design.control.n_epoch, online_epochs=design.online.n_epoch,
                    pb_prior=design.prior_weight)
    return design.at(body, seed), info
