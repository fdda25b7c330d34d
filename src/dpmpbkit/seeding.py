"""Named seed streams: every random number of the study comes from one of these.

A stream is ``numpy.random.SeedSequence([seed, stream key, *indices])``: the keys below
are fixed (changing one changes every result drawn from it), and the indices say which
run, body state or trial within the stream. Two streams never share a key, so e.g. the
push trials of every controller are the same trials, and the tuning of PD never sees them.
"""

from __future__ import annotations

import numpy as np

# stream name -> key. The collection streams use the method's index in
# config.COLLECTION_METHODS as their key (E1), offset by 10 for E8's shoe collection.
STREAMS = {
    "collect": 0,  # + method index: E1, one sub-stream per body state
    "collect_shoes": 10,  # + method index: E8's shoe x posture collection
    "train": 100,  # one per training run (its index in params.yaml's train_runs)
    "online": 200,  # E4: (method index, test state index)
    "pd_tuning": 300,  # the push trials the tuned PD is searched on
    "wrong_pb": 310,  # E6: online adaptation in the wrong body states
    "push_trials": 400,  # E5-E7: the trials every controller meets
    "shoes_online": 500,  # E8: online adaptation at the test states
    "shoes_push": 600,  # E8: the push trials
    "collect_drawn": 20,  # + method index: ours, the drawn body states' collection
    "drawn_states": 700,  # ours: the Latin-hypercube draw of the training body states
    "generalisation_online": 800,  # E9: (state index, repeat) online adaptations
    "generalisation_push": 900,  # E9: the trials at each state (the same for every controller)
    "collect_rate": 1000,  # + 10 x rate index + method index: E10's collection at each control rate
    "rate_train": 1100,  # E10: training of each rate's model (rate index)
    "rate_pd_tuning": 1200,  # E10: the PD tuning trials at each rate (rate index)
    "rate_push": 1300,  # E10: the push trials at each rate (rate index; the base rate uses push_trials)
    "rate_online": 1400,  # E10: the online adaptations at each rate (rate index, repeat)
    "generalisation_pulse": 910,  # E9: standing at each trained state for the gate's reference pulse response
    "step_response": 1500,  # E11: the CoP response to a step of theta_ref (MyoLeg)
    "drawn_standing": 710,  # ours: (state index, attempt) standing check of each drawn training state
    "drawn_redraw": 720,  # ours: (state index, attempt) redraw of a drawn state that cannot stand
}


WORD = 2 ** 32  # SeedSequence splits a larger integer into several 32-bit words


def _words(seed: int, indices) -> None:
    """ValueError unless the seed and every index is one 32-bit word: a larger one would be
    split into two words, and the stream could equal another (2**32, key k equals 0, 1, k)."""
    for what, value in (("seed", seed), *(("index", i) for i in indices)):
        if not 0 <= int(value) < WORD:
            raise ValueError(f"{what} {value}: must be in [0, 2**32) for seed streams to stay apart")


def stream(seed: int, name: str, *indices: int) -> np.random.SeedSequence:
    """The seed sequence of stream ``name`` (a key of :data:`STREAMS`) for ``indices``."""
    if name not in STREAMS:
        raise KeyError(f"unknown seed stream {name!r}; known: {sorted(STREAMS)}")
    _words(seed, indices)
    return np.random.SeedSequence([seed, STREAMS[name], *indices])


def stream_seed(seed: int, name: str, *indices: int) -> int:
    """One integer seed drawn from :func:`stream` (for an RNG, torch.manual_seed, ...)."""
    return int(stream(seed, name, *indices).generate_state(1)[0])


def collect_stream(seed: int, method_key: int, state: int) -> np.random.SeedSequence:
    """The seed sequence of body state ``state`` of a collection whose key is ``method_key``
    (see :func:`collection_key`)."""
    _words(seed, (method_key, state))
    return np.random.SeedSequence([seed, method_key, state])


def collection_key(method_index: int, experiment: str) -> int:
    """The stream key of a collection: the method's index (E1, experiment "sim"), or 10 + it
    (E8's "shoes"), or 20 + it (ours, "drawn")."""
    base = {"sim": "collect", "shoes": "collect_shoes", "drawn": "collect_drawn"}[experiment]
    return STREAMS[base] + method_index


def rate_collection_key(method_index: int, rate_index: int) -> int:
    """The stream key of E10's collection at control rate ``rate_index`` (1 onwards; the base
    rate reuses E1's): 1000 + 10 x the rate's index + the method's index."""
    if rate_index < 1 or not 0 <= method_index < 10:
        raise ValueError(f"rate index {rate_index} (>= 1) or method index {method_index} (0-9) out of range")
    return STREAMS["collect_rate"] + 10 * rate_index + method_index


def child_seeds(seed: int | np.random.SeedSequence, n: int) -> list[int]:
    """``n`` independent integer seeds spawned from ``seed`` (e.g. robot noise and command policy)."""
    parent = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
    return [int(s.generate_state(1)[0]) for s in parent.spawn(n)]
