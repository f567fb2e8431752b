"""Actors: the SB3 actor's recurrent fast path against stock ``predict``, per-agent state handling."""

from __future__ import annotations

import numpy as np
import torch as th
from sb3_contrib import RecurrentPPO

from sb3_avt.common.actors import SB3Actor
from sb3_avt.envs import SingleAgentEnv, parallel_env
from sb3_avt.policies.meta import meta_policy_kwargs


def _model():
    env = SingleAgentEnv(parallel_env(num_distractors=(0, 3), scripted=("target", "distractor")), "tracker")
    return env, RecurrentPPO(
        "MultiInputLstmPolicy",
        env,
        n_steps=8,
        batch_size=8,
        policy_kwargs=meta_policy_kwargs("tracker"),
        seed=0,
    )


def test_recurrent_fast_path_matches_stock_predict():
    env, model = _model()
    space = env.observation_space
    agents = ["a", "b", "c"]
    actor = SB3Actor(model, deterministic=False)
    actor.reset(agents)
    state, starts = None, np.ones(3, dtype=bool)
    for t in range(6):
        obs = {a: {k: s.sample() for k, s in space.spaces.items()} for a in agents}
        batch = {k: np.stack([obs[a][k] for a in agents]) for k in space.spaces}
        th.manual_seed(t)
        expected, state = model.predict(batch, state=state, episode_start=starts, deterministic=False)
        th.manual_seed(t)
        got = actor.act(obs)
        assert [got[a] for a in agents] == expected.tolist()
        for k, a in enumerate(agents):
            np.testing.assert_allclose(actor._state[a][0], state[0][:, k : k + 1], atol=1e-6)
        starts = np.zeros(3, dtype=bool)
    env.close()


def test_reset_clears_only_the_given_agents():
    env, model = _model()
    actor = SB3Actor(model)
    space = env.observation_space
    obs = {a: {k: s.sample() for k, s in space.spaces.items()} for a in ("x", "y")}
    actor.reset(["x", "y"])
    actor.act(obs)
    kept = actor._state["y"]
    actor.reset(["x"])
    assert actor._state["x"] is None and actor._start["x"]
    assert actor._state["y"] is kept and not actor._start["y"]
    actor.forget(["x"])
    assert "x" not in actor._state
    env.close()
