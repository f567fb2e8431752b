"""rl-baselines3-zoo's PPO hyperparameters for the package's gymnasium ids, in the form
``--conf-file`` takes a python package::

    python -m rl_zoo3.train --algo ppo --env sb3_avt/Nav-2-v0 --gym-packages sb3_avt --conf-file sb3_avt.configs.rl_zoo

rl_zoo3 reads :data:`hyperparams`, the YAML file ``rl_zoo_ppo.yaml`` beside this module (one entry
per id of :func:`sb3_avt.registration.env_ids`, ``policy: MultiInputPolicy`` for the Dict
observation), loaded with ``yaml.safe_load``; from a clone ``--conf-file
sb3_avt/configs/rl_zoo_ppo.yaml`` names the file itself.
"""

from __future__ import annotations

from importlib import resources
from typing import Any

import yaml

#: the YAML file, package data beside this module
HYPERPARAMS_FILE = "rl_zoo_ppo.yaml"

#: env id -> PPO's hyperparameters, as rl_zoo3 reads them (``n_envs``, ``n_timesteps`` and ``policy`` its own keys)
hyperparams: dict[str, dict[str, Any]] = yaml.safe_load(
    resources.files("sb3_avt.configs").joinpath(HYPERPARAMS_FILE).read_text()
)
