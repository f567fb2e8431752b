"""A pool tracker rebuilt with more inputs in its grounded state (range readings, its own motion),
acting as it did without them.

Issue 14 asks whether the meta tracker follows more closely once it can see the walls it backs
into. Retraining the whole meta stage to find out costs 90 minutes a try on the development
machine, fine-tuning 30, so the lever is first tried by fine-tuning the pool's self-play tracker
with the readings added: :func:`widened_model` builds the same algorithm on an env that gives
them, copies every parameter, and starts the LSTM input weights of the new features at zero
(:func:`~sb3_avt.policies.meta.widen_inputs`; the same for the tracker's ``motion``). The optimizer starts fresh, as in every
fine-tuning here: the pool's snapshots are saved without their Adam state.
"""

from __future__ import annotations

from typing import Any

from stable_baselines3.common.base_class import BaseAlgorithm

from sb3_avt.envs.observations import TrackerView
from sb3_avt.policies.meta import EXTRA_INPUTS, widen_inputs
from sb3_avt.pool.zoo import Entry, Zoo
from sb3_avt.pool.zoo_format import decode_kwargs


def widened_model(pool: Zoo, entry: Entry, env: Any, overrides: dict[str, Any]) -> BaseAlgorithm:
    """The algorithm of ``entry`` (a meta tracker) rebuilt on ``env``, whose tracker observation
    holds ``ranges`` and / or ``motion`` that the entry's does not, with ``overrides`` of its
    constructor arguments."""
    source = pool.load(entry, load_optimizer=False)  # its own spaces
    kwargs = {**decode_kwargs(entry.algorithm_kwargs, f"{pool.path_of(entry)} algorithm_kwargs"), **overrides}
    policy_kwargs = dict(source.policy_kwargs)
    extractor = dict(policy_kwargs.get("features_extractor_kwargs", {}))
    space = env.observation_space
    view = TrackerView.of(space)
    for flag, on in zip(EXTRA_INPUTS, view.all_readings().values(), strict=True):
        if on:
            extractor[flag] = True
    policy_kwargs["features_extractor_kwargs"] = extractor
    model = type(source)(source.policy_class, env, policy_kwargs=policy_kwargs, device="cpu", **kwargs)
    widen_inputs(source.policy, model.policy)
    return model
