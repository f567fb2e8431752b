"""A model's policy as plain data, to send to another process or node and rebuild there.

The message holds what a pool entry's manifest holds (the allow-listed policy class, its JSON
keyword arguments, the spaces) and the parameters as numpy arrays, no pickled object. The
receiver rebuilds the policy with the pool's allow-list (:func:`~sb3_avt.pool.zoo_format`), so a
message is no more trusted than a pool entry. Used by the Ray self-play VecEnv to send the current
models of the frozen roles to its actors at every phase change.

Example:
    >>> message = policy_message(model)  # doctest: +SKIP
    >>> policy = policy_from_message(message)  # acts as model.policy does, bit for bit  # doctest: +SKIP
"""

from __future__ import annotations

import inspect
from typing import Any

import numpy as np
import torch as th
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.policies import BasePolicy

from sb3_avt.pool.zoo_format import (
    ZooError,
    _resolve,
    class_path,
    decode_kwargs,
    encode_kwargs,
    space_from_json,
    space_to_json,
)

__all__ = ["policy_from_message", "policy_message"]

WHERE = "a policy message"


def policy_message(model: BaseAlgorithm) -> dict[str, Any]:
    """The policy of the SB3 ``model`` as plain data: class, keyword arguments, spaces, parameters.

    Raises:
        ZooError: a policy class or keyword argument the pool's allow-list does not take.
    """
    policy = class_path(model.policy_class)
    _resolve(policy, "policy", WHERE)
    return {
        "policy": policy,
        "policy_kwargs": encode_kwargs(dict(model.policy_kwargs)),
        "use_sde": bool(getattr(model, "use_sde", False)),
        "observation_space": space_to_json(model.observation_space),
        "action_space": space_to_json(model.action_space),
        "state": {k: v.detach().cpu().numpy().copy() for k, v in model.policy.state_dict().items()},
    }


def policy_from_message(message: dict[str, Any], device: th.device | str = "cpu") -> BasePolicy:
    """The inference policy (eval mode) described by a :func:`policy_message`.

    Raises:
        ZooError: a class outside the allow-list, or parameters that do not fit the class.
    """
    cls = _resolve(message["policy"], "policy", WHERE)
    kwargs = dict(decode_kwargs(message["policy_kwargs"], f"{WHERE} policy_kwargs"))
    if "use_sde" in inspect.signature(cls).parameters and "use_sde" not in kwargs:
        kwargs["use_sde"] = bool(message.get("use_sde", False))
    policy = cls(
        space_from_json(message["observation_space"]),
        space_from_json(message["action_space"]),
        lambda _: 0.0,
        **kwargs,
    )
    state = {k: th.from_numpy(np.array(v, copy=True)) for k, v in message["state"].items()}
    try:
        policy.load_state_dict(state, strict=True)
    except (RuntimeError, TypeError) as e:
        raise ZooError(f"{WHERE} does not fit {message['policy']}: {' '.join(str(e).split())}") from e
    policy = policy.to(device)
    policy.set_training_mode(False)  # eval mode only, as a pool's frozen snapshot (see zoo.rebuild_policy)
    return policy
