"""The self-play VecEnv on Ray actors (issue 17, item 2): the same trajectories as the local VecEnv
with deterministic opponents and the same seeds, a self-play run on it, nothing of Ray left behind."""

from __future__ import annotations

import numpy as np
import pytest

from sb3_avt.common.actors import RandomActor, SB3Actor
from sb3_avt.envs.config import EnvConfig
from sb3_avt.selfplay.vec_env import FixedOpponents, SelfPlayVecEnv

ray = pytest.importorskip("ray")

from sb3_avt.selfplay.ray_vec_env import RaySelfPlayVecEnv, opponent_spec  # noqa: E402


def _concat(parts: list[list[tuple]]) -> list[tuple]:
    """The rollouts of several local VecEnvs side by side, as one VecEnv of all their games."""
    joined = []
    for items in zip(*parts, strict=True):
        row = []
        for k in range(len(items[0])):
            first = items[0][k]
            if isinstance(first, dict):
                row.append({key: np.concatenate([it[k][key] for it in items]) for key in first})
            else:
                row.append(np.concatenate([it[k] for it in items]))
        joined.append(tuple(row))
    return joined


def _same(a: list[tuple], b: list[tuple]) -> None:
    for step, (x, y) in enumerate(zip(a, b, strict=True)):
        for u, v in zip(x, y, strict=True):
            if isinstance(u, dict):
                for key in u:
                    np.testing.assert_array_equal(u[key], v[key], err_msg=f"step {step} {key}")
            else:
                np.testing.assert_array_equal(u, v, err_msg=f"step {step}")


def test_frozen_model_opponents_replay_the_local_games_with_the_same_seeds(meta_model) -> None:
    """Actor k plays the episodes of a local VecEnv seeded ``seed + k``, its frozen opponents sent as
    plain data (:mod:`sb3_avt.pool.portable`) acting deterministically, as the local ones do."""
    started = not ray.is_initialized()
    game = EnvConfig(num_distractors=1, max_steps=12)
    frozen = {r: SB3Actor(meta_model(r, 3), deterministic=True) for r in ("tracker", "distractor")}
    env = RaySelfPlayVecEnv(game, "target", FixedOpponents(frozen), num_actors=2, games_per_actor=1, seed=9)
    try:
        actions = np.random.default_rng(0).integers(7, size=(30, 2))
        env.seed(9)
        remote = [(env.reset(),)] + [env.step(a)[:3] for a in actions]
    finally:
        env.close()
    reference_parts = []
    for k in range(2):
        e = SelfPlayVecEnv(game, "target", FixedOpponents(frozen), num_games=1, seed=9 + k)
        try:
            e.seed(9 + k)
            reference_parts.append([(e.reset(),)] + [e.step(a[k : k + 1])[:3] for a in actions])
        finally:
            e.close()
    _same(remote, _concat(reference_parts))
    if started:
        assert not ray.is_initialized()  # the VecEnv that started Ray shut it down


def test_scripted_games_match_the_local_ones_action_for_action() -> None:
    scripted = EnvConfig(num_distractors=2, max_steps=10, scripted=("target", "distractor"))
    actions = np.random.default_rng(1).integers(7, size=(25, 4))
    env = RaySelfPlayVecEnv(scripted, "tracker", FixedOpponents({}), num_actors=2, games_per_actor=2, seed=3)
    try:
        env.seed(3)
        remote = [(env.reset(),)] + [env.step(a)[:3] for a in actions]
        assert env.get_attr("render_mode") == [None] * 4
    finally:
        env.close()
    parts = []
    for k in range(2):
        e = SelfPlayVecEnv(scripted, "tracker", FixedOpponents({}), num_games=2, seed=3 + k)
        try:
            e.seed(3 + k)
            parts.append([(e.reset(),)] + [e.step(a[2 * k : 2 * k + 2])[:3] for a in actions])
        finally:
            e.close()
    _same(remote, _concat(parts))


def test_opponents_that_cannot_travel_are_refused_in_one_line() -> None:
    with pytest.raises(ValueError, match="sends SB3 models as opponents; role 'target' is a RandomActor"):
        opponent_spec(FixedOpponents({"target": RandomActor(np.random.default_rng(0), 7)}))
    with pytest.raises(ValueError, match="num_actors=0 invalid; valid: a positive int"):
        RaySelfPlayVecEnv(EnvConfig(), "tracker", FixedOpponents({}), num_actors=0)


def test_self_play_on_the_ray_backend_runs_and_leaves_no_ray_behind(tmp_path, tiny_meta) -> None:
    from sb3_avt.pool.zoo import Zoo
    from sb3_avt.selfplay.trainer import AlternatingSelfPlay

    config = tiny_meta(tmp_path, total=200, **{"selfplay.backend": "ray", "selfplay.ray_actors": 2})
    assert config.selfplay.backend == "ray"
    trainer = AlternatingSelfPlay(config, progress=False)
    try:
        assert (
            isinstance(trainer.envs["tracker"], RaySelfPlayVecEnv) and trainer.envs["tracker"].num_games == 4
        )
        state = trainer.run()
    finally:
        trainer.close()
    assert state["interactions"] >= 200
    assert [e.step for e in Zoo.open(tmp_path / "zoo").entries("target")][-1] == 200
    assert not ray.is_initialized()


def test_scripted_games_split_over_the_actors_as_the_last_games_of_the_local_layout(meta_model) -> None:
    """``scripted_games`` counts all the games: the last ones are the walkers' wherever they run, so
    actor 0 of 2 x 2 games holds one of 3 scripted games and actor 1 holds two."""
    game = EnvConfig(num_distractors=1, max_steps=10)
    frozen = {r: SB3Actor(meta_model(r, 4), deterministic=True) for r in ("target", "distractor")}
    actions = np.random.default_rng(2).integers(7, size=(25, 4))
    env = RaySelfPlayVecEnv(
        game, "tracker", FixedOpponents(frozen), num_actors=2, games_per_actor=2, seed=5, scripted_games=3
    )
    try:
        assert env.scripted_games == 3 and env.num_games == 4
        env.seed(5)
        remote = [(env.reset(),)] + [env.step(a)[:3] for a in actions]
    finally:
        env.close()
    parts = []
    for k, scripted in enumerate((1, 2)):
        e = SelfPlayVecEnv(
            game, "tracker", FixedOpponents(frozen), num_games=2, seed=5 + k, scripted_games=scripted
        )
        try:
            e.seed(5 + k)
            parts.append([(e.reset(),)] + [e.step(a[2 * k : 2 * k + 2])[:3] for a in actions])
        finally:
            e.close()
    _same(remote, _concat(parts))
    with pytest.raises(ValueError, match="scripted_games=5 invalid; valid: 0 to num_games=4"):
        RaySelfPlayVecEnv(
            game, "tracker", FixedOpponents({}), num_actors=2, games_per_actor=2, scripted_games=5
        )


def test_fine_tuning_on_the_ray_backend_splits_its_games_and_leaves_no_ray_behind(tmp_path, tiny_finetune):
    from sb3_avt.selfplay.config import MetaConfig

    entry = tiny_finetune(
        tmp_path,
        "finetune.interactions=32",
        "finetune.navigator_games=1",
        "selfplay.backend=ray",
        "selfplay.ray_actors=2",
    )
    assert entry.metrics["meta_tracker"] and entry.metrics["finetune_interactions"] >= 32
    assert not ray.is_initialized()
    with pytest.raises(
        ValueError, match="finetune.num_games=3 invalid with selfplay.backend=ray; valid: a multiple"
    ):
        MetaConfig.from_preset("quick", ["selfplay.backend=ray", "finetune.num_games=3"])
