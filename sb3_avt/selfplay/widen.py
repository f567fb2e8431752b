"""A pool tracker rebuilt with range readings in its grounded state, acting as it did without them.

Issue 14 asks whether the meta tracker follows more closely once it can see the walls it backs
into. Retraining the whole meta stage to find out costs 90 minutes a try on the development
machine, fine-tuning 30, so the lever is first tried by fine-tuning the pool's self-play tracker
with the readings added: :func:`widened_model` builds the same algorithm on an env that gives
them, copies every parameter and the Adam moments, and starts the LSTM input weights of the new
features at zero (:func:`~sb3_avt.policies.meta.widen_for_ranges`).
"""

from __future__ import annotations

from typing import Any

import torch as th
from stable_baselines3.common.base_class import BaseAlgorithm

from sb3_avt.policies.meta import widen_for_ranges
from sb3_avt.pool.zoo import Entry, Zoo
from sb3_avt.pool.zoo_format import decode_kwargs


def widened_model(pool: Zoo, entry: Entry, env: Any, overrides: dict[str, Any]) -> BaseAlgorithm:
    """The algorithm of ``entry`` (a meta tracker without range readings) rebuilt on ``env``, whose
    tracker observation holds ``ranges``, with ``overrides`` of its constructor arguments."""
    source = pool.load(entry)  # its own spaces, optimizer included
    kwargs = {**decode_kwargs(entry.algorithm_kwargs, f"{pool.path_of(entry)} algorithm_kwargs"), **overrides}
    policy_kwargs = dict(source.policy_kwargs)
    policy_kwargs["features_extractor_kwargs"] = {
        **policy_kwargs.get("features_extractor_kwargs", {}),
        "use_ranges": True,
    }
    model = type(source)(source.policy_class, env, policy_kwargs=policy_kwargs, device="cpu", **kwargs)
    widen_for_ranges(source.policy, model.policy)
    _widen_optimizer(source.policy, model.policy)
    return model


def _widen_optimizer(source: th.nn.Module, target: th.nn.Module) -> None:
    """Give ``target``'s optimizer ``source``'s state, each moment zero-padded to the wider shapes
    (so the copied weights keep their Adam history and the new ones start without one)."""
    state = source.optimizer.state_dict()
    shapes = [p.shape for p in target.parameters()]
    for index, moments in state["state"].items():
        for key, value in moments.items():
            if th.is_tensor(value) and value.dim() == 2 and value.shape != shapes[index]:
                grown = value.new_zeros(shapes[index])
                grown[:, : value.shape[1]] = value
                moments[key] = grown
    for group in state["param_groups"]:  # the learning rate is the target's (the fine-tuning's)
        group["lr"] = target.optimizer.param_groups[0]["lr"]
    target.optimizer.load_state_dict(state)
