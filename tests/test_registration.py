"""gymnasium ids: ``gymnasium.make("sb3_avt/Nav-x-v0")`` builds the tracker's Nav-x view (issue 16, item 1)."""

from __future__ import annotations

import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from stable_baselines3 import PPO

import sb3_avt  # noqa: F401  (registers the ids)
from sb3_avt.envs import MAX_DISTRACTORS, SingleAgentEnv
from sb3_avt.registration import NAV_DISTRACTORS, env_ids


def test_every_scene_and_distractor_count_has_an_id():
    assert list(NAV_DISTRACTORS) == list(range(MAX_DISTRACTORS + 1))
    ids = env_ids()
    assert len(ids) == 15 and ids[0] == "sb3_avt/Nav-0-v0" and ids[-1] == "sb3_avt/Parking-Nav-4-v0"
    assert all(i in gym.registry for i in ids)
    spec = gym.spec("sb3_avt/Urban-Nav-3-v0")
    assert spec.kwargs == {"scene": "urban", "num_distractors": 3} and spec.max_episode_steps is None


def test_make_builds_the_nav_setting_and_passes_gymnasiums_checker():
    env = gym.make(
        "sb3_avt/Nav-2-v0", observation="image", image_size=64, max_steps=6, render_mode="rgb_array"
    )
    base = env.unwrapped
    assert isinstance(base, SingleAgentEnv) and base.env.config.scripted == ("target", "distractor")
    assert base.env.config.num_distractors == 2 and env.metadata["render_fps"] == 10
    obs, _ = env.reset(seed=0)
    assert obs.shape == (64, 64, 3) and env.render().shape == (64, 64, 3)
    steps = 0
    while True:
        obs, reward, terminated, truncated, info = env.step(0)
        steps += 1
        if terminated or truncated:
            break
    assert steps <= 6 and np.isfinite(reward)
    env.close()
    checked = gym.make("sb3_avt/Nav-1-v0", observation="state", max_steps=8).unwrapped
    check_env(checked, skip_render_check=True)
    checked.close()
    with pytest.raises(ValueError, match="scripted is fixed"):
        gym.make("sb3_avt/Nav-1-v0", scripted=("target",))


def test_sb3_trains_on_an_id_and_record_video_writes_at_ten_fps(tmp_path):
    env = gym.make("sb3_avt/Nav-0-v0", observation="state", max_steps=16)
    model = PPO("MultiInputPolicy", env, n_steps=16, batch_size=16, n_epochs=1, seed=0, device="cpu")
    model.learn(32)
    assert model.num_timesteps >= 32
    env.close()
    video = gym.wrappers.RecordVideo(
        gym.make(
            "sb3_avt/Nav-0-v0", observation="image", image_size=64, max_steps=5, render_mode="rgb_array"
        ),
        str(tmp_path / "videos"),
        episode_trigger=lambda _: True,
        disable_logger=True,
    )
    assert video.frames_per_sec == 10
    video.reset(seed=0)
    done = False
    while not done:
        _, _, terminated, truncated, _ = video.step(0)
        done = terminated or truncated
    video.close()
    assert list((tmp_path / "videos").glob("*.mp4"))


def test_the_module_prefix_reaches_the_ids_from_a_fresh_interpreter():
    code = "import gymnasium as g; e = g.make('sb3_avt:sb3_avt/Nav-0-v0', max_steps=3); print(e.spec.id)"
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=300, check=True
    )
    assert out.stdout.strip().splitlines()[-1] == "sb3_avt/Nav-0-v0"


def test_the_readmes_loading_example_runs():
    """The README's "Loading a shipped model" block, as written, on the shipped teacher."""
    from pathlib import Path

    readme = (Path(__file__).parents[1] / "README.md").read_text()
    after = readme.split("Loading a shipped model the SB3 way", 1)[1]
    code = after.split("```python\n", 1)[1].split("```", 1)[0]
    scope: dict = {}
    exec(compile(code, "README.md", "exec"), scope)  # noqa: S102 - the project's own README
    from sb3_contrib import RecurrentPPO

    assert scope["done"] and isinstance(scope["model"], RecurrentPPO)
