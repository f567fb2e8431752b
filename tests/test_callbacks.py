"""The one-job SB3 callbacks the trainers compose per phase (sb3_avt.selfplay.callbacks)."""

from __future__ import annotations

import io

from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import CallbackList
from stable_baselines3.common.env_util import make_vec_env
from tqdm.auto import tqdm

from sb3_avt.selfplay.callbacks import CountSteps, ProgressBar, StopAfterSeconds, StopAfterSteps


def _model() -> PPO:
    env = make_vec_env("CartPole-v1", n_envs=2, seed=0)
    return PPO("MlpPolicy", env, n_steps=8, batch_size=16, n_epochs=1, seed=0, device="cpu")


def test_steps_are_counted_per_game_and_the_budget_stops_learn() -> None:
    model, counted = _model(), []
    bar = tqdm(total=100, file=io.StringIO())
    model.learn(
        10**9, callback=CallbackList([CountSteps(counted.append), StopAfterSteps(20), ProgressBar(bar)])
    )
    # every vectorised step counts both games; learn stops at the step that reaches the budget
    assert counted == [2] * 10 and model.num_timesteps == 20 and bar.n == 20
    model.learn(10**9, callback=StopAfterSteps(5), reset_num_timesteps=False)
    assert model.num_timesteps == 26  # 3 steps of 2 games: the first count >= 5


def test_the_wall_clock_budget_stops_learn_on_the_passed_clock() -> None:
    ticks = iter(range(10**6))
    model = _model()
    model.learn(10**9, callback=StopAfterSeconds(7, clock=lambda: float(next(ticks))))
    # the clock reads 0 at the start and one more at each step: the 7th step sees 7 - 0 >= 7
    assert model.num_timesteps == 14
