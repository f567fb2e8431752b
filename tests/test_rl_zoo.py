"""rl-baselines3-zoo's hyperparameters file for the gymnasium ids: one entry per id, a policy that
fits the Dict observation, and (where rl_zoo3 is installed: ``pip install 'sb3_avt[rlzoo]'``) the
README's command trains."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import pytest
import yaml
from stable_baselines3 import PPO

from sb3_avt.configs.rl_zoo import HYPERPARAMS_FILE, hyperparams
from sb3_avt.registration import env_ids

ROOT = Path(__file__).parents[1]
RL_ZOO_KEYS = ("n_envs", "n_timesteps", "policy", "normalize")  # rl_zoo3's, not PPO's


def test_every_id_has_its_hyperparameters_read_safely():
    path = ROOT / "sb3_avt" / "configs" / HYPERPARAMS_FILE
    assert yaml.safe_load(path.read_text()) == hyperparams
    assert list(hyperparams) == env_ids()
    assert all(h["policy"] == "MultiInputPolicy" for h in hyperparams.values())


def test_the_hyperparameters_build_ppo_on_the_id():
    """What rl_zoo3 passes to PPO (its own keys taken out) builds on the env the id makes."""
    entry = dict(hyperparams["sb3_avt/Nav-2-v0"])
    kwargs = {k: v for k, v in entry.items() if k not in RL_ZOO_KEYS}
    env = gym.make("sb3_avt/Nav-2-v0")
    try:
        model = PPO(entry["policy"], env, **kwargs, device="cpu")
        assert model.n_steps == entry["n_steps"] and model.ent_coef == entry["ent_coef"]
    finally:
        env.close()


@pytest.mark.skipif(
    importlib.util.find_spec("rl_zoo3") is None, reason="rl_zoo3 not installed (pip install 'sb3_avt[rlzoo]')"
)
def test_the_readme_rl_zoo_command_trains(tmp_path):
    readme = (ROOT / "README.md").read_text()
    command = "python -m rl_zoo3.train --algo ppo --env sb3_avt/Nav-2-v0 --gym-packages sb3_avt --conf-file sb3_avt.configs.rl_zoo"
    assert command in readme
    tiny = ["-n", "128", "--hyperparams", "n_envs:1", "n_steps:64", "batch_size:32", "n_epochs:1"]
    args = [
        sys.executable,
        *command.split()[1:],
        *tiny,
        "--log-folder",
        str(tmp_path / "logs"),
        "--seed",
        "0",
    ]
    done = subprocess.run(args, cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    assert (tmp_path / "logs" / "ppo" / "sb3_avt-Nav-2-v0_1" / "sb3_avt-Nav-2-v0.zip").is_file()
