"""Bad input gets a clear error naming the bad value; no half-built env, no leaked PyBullet client."""

from __future__ import annotations

import gc

import numpy as np
import pybullet as pb
import pytest

from sb3_avt.envs import EnvClosedError, SingleAgentEnv, parallel_env


def _open_clients() -> int:
    # PyBullet hands out client ids from a small table; count the ones connected.
    return sum(pb.getConnectionInfo(i)["isConnected"] for i in range(32))


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"scene": "moon"}, r"unknown scene 'moon'.*parking.*simple_room.*urban"),
        ({"num_distractors": 5}, r"num_distractors=5 out of range.*0\.\.4"),
        ({"num_distractors": (3, 1)}, r"num_distractors=\(3, 1\) out of range"),
        ({"num_distractors": (-1, 2)}, r"out of range"),
        ({"num_distractors": "two"}, r"num_distractors='two' invalid"),
        ({"image_size": 16}, r"image_size=16 invalid.*32\.\.512"),
        ({"image_size": 120.0}, r"image_size=120.0 invalid"),
        ({"observation": "depth"}, r"unknown observation 'depth'.*state.*image.*both"),
        ({"max_steps": 0}, r"max_steps=0 invalid"),
        ({"scripted": ("tracker",)}, r"scripted roles \['tracker'\] unknown.*target.*distractor"),
        ({"scripted": "target"}, r"scripted='target' invalid; valid: a tuple of roles.*\('target',\)"),
        ({"renderer": "vulkan"}, r"unknown renderer 'vulkan'"),
    ],
)
def test_bad_config_is_rejected_before_any_client_opens(kwargs, message):
    before = _open_clients()
    with pytest.raises(ValueError, match=message):
        parallel_env(**kwargs)
    assert _open_clients() == before


NOT_ACTIONS = [
    7,
    -1,
    2.5,
    3.0,
    np.float32(2),
    "left",
    "2",
    None,
    True,
    np.bool_(False),
    [1, 2],
    np.array([3]),
]


@pytest.mark.parametrize("action", NOT_ACTIONS, ids=repr)
def test_action_outside_discrete7_is_rejected(action):
    env = parallel_env(num_distractors=0, scripted=("target",))
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"action of 'tracker' must be an int in Discrete\(7\)") as info:
        env.step({"tracker": action})
    assert repr(action) in str(info.value) and type(action).__name__ in str(info.value)
    env.close()


@pytest.mark.parametrize("action", NOT_ACTIONS, ids=repr)
def test_single_agent_env_takes_integers_only(action):
    env = SingleAgentEnv(parallel_env(num_distractors=0, scripted=("target",)))
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"action of 'tracker' must be an int in Discrete\(7\)"):
        env.step(action)
    env.step(np.int64(2))  # the refused action left the episode as it was
    env.close()


def test_numpy_integer_actions_are_accepted():
    env = parallel_env(num_distractors=0, scripted=("target",))
    env.reset(seed=0)
    env.step({"tracker": np.int64(3)})
    env.step({"tracker": np.uint8(3)})
    env.step({"tracker": np.array(2)})  # 0-d, what SB3's predict returns for one observation
    env.close()
    single = SingleAgentEnv(parallel_env(num_distractors=0, scripted=("target",)))
    single.reset(seed=0)
    for action in (3, np.int32(1), np.array(2)):
        single.step(action)
    single.close()


@pytest.mark.parametrize("actions", [None, 3, [0], "tracker"], ids=repr)
def test_actions_that_are_not_a_dict(actions):
    env = parallel_env(num_distractors=0, scripted=("target",))
    env.reset(seed=0)
    with pytest.raises(TypeError, match=r"actions must be a dict of agent -> int action.*live agents"):
        env.step(actions)
    env.close()


def test_missing_and_unknown_agents_in_actions():
    env = parallel_env(num_distractors=1)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"actions missing for agents \['distractor_0'\]"):
        env.step({"tracker": 0, "target": 0})
    with pytest.raises(ValueError, match="not live"):
        env.step({"tracker": 0, "target": 0, "distractor_0": 0, "distractor_3": 0})
    env.close()


def test_reset_option_outside_range():
    env = parallel_env(num_distractors=(0, 2))
    with pytest.raises(ValueError, match=r"num_distractors'\]=3 outside this env's range 0\.\.2"):
        env.reset(seed=0, options={"num_distractors": 3})
    env.reset(seed=0, options={"num_distractors": 2})
    assert env.num_distractors == 2
    env.reset(seed=0, options={"num_distractors": np.int64(1)})
    assert env.num_distractors == 1
    env.close()


@pytest.mark.parametrize(
    ("options", "error", "message"),
    [
        ({"num_distractors": 1.5}, ValueError, r"num_distractors'\]=1.5 invalid; valid: an int in 0\.\.2"),
        ({"num_distractors": "1"}, ValueError, r"num_distractors'\]='1' invalid"),
        ({"num_distractors": True}, ValueError, r"num_distractors'\]=True invalid"),
        ("num_distractors=1", TypeError, r"options must be a dict or None, got str"),
    ],
)
def test_bad_reset_options(options, error, message):
    env = parallel_env(num_distractors=(0, 2))
    with pytest.raises(error, match=message):
        env.reset(seed=0, options=options)
    env.reset(seed=0, options={})  # SB3's vec envs pass an empty dict
    env.close()


def test_unknown_reset_options_are_named_in_a_warning():
    env = parallel_env(num_distractors=(0, 2))
    with pytest.warns(
        UserWarning, match=r"reset options \['bogus'\] unknown, ignored; valid: \['num_distractors'\]"
    ):
        env.reset(seed=0, options={"bogus": 1, "num_distractors": 2})
    assert env.num_distractors == 2
    env.close()


def test_a_closed_env_says_so():
    env = parallel_env(num_distractors=0, scripted=("target",), render_mode="rgb_array")
    env.reset(seed=0)
    env.close()
    assert env.closed
    for call, name in (
        (lambda: env.reset(seed=0), "reset"),
        (lambda: env.step({"tracker": 0}), "step"),
        (env.render, "tracker_view"),
        (env.target_box, "target_box"),
    ):
        with pytest.raises(EnvClosedError, match=rf"{name}\(\) called on a closed env"):
            call()
    single = SingleAgentEnv(parallel_env(num_distractors=0, scripted=("target",)))
    single.reset(seed=0)
    single.close()
    with pytest.raises(RuntimeError, match=r"step\(\) called on a closed env"):
        single.step(0)
    with pytest.raises(RuntimeError, match=r"reset\(\) called on a closed env"):
        single.reset(seed=0)


def test_close_releases_the_client_and_is_idempotent():
    before = _open_clients()
    env = parallel_env(observation="image", image_size=32)
    env.reset(seed=0)
    assert _open_clients() == before + 1
    env.close()
    env.close()
    assert _open_clients() == before


def _rss_kib() -> int:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * 4


def test_many_resets_and_closes_do_not_grow_memory():
    before = _open_clients()
    env = parallel_env(num_distractors=(0, 4), observation="both", image_size=48, augment=True)
    for s in range(100):
        env.reset(seed=s)
    gc.collect()
    rss0 = _rss_kib()
    for s in range(1000):
        env.reset(seed=s)
    gc.collect()
    resets = _rss_kib() - rss0  # measured before the close: the first new clients may take fresh heap
    env.close()
    for _ in range(20):
        parallel_env(num_distractors=(0, 4), observation="image", image_size=32).close()
    # Warm up once more, then 200 create/reset/close cycles must not grow the process.
    gc.collect()
    rss1 = _rss_kib()
    for s in range(200):
        e = parallel_env(num_distractors=(0, 4), observation="image", image_size=32)
        e.reset(seed=s)
        e.close()
    gc.collect()
    rss2 = _rss_kib()
    assert _open_clients() == before
    assert resets < 8 * 1024, f"1000 resets grew RSS by {resets} KiB"
    assert rss2 - rss1 < 8 * 1024, f"200 create/close cycles grew RSS by {rss2 - rss1} KiB"


def test_a_stage_game_section_is_the_env_config_it_names():
    """The meta and distillation stages' ``game`` sections reach the env field for field
    (``EnvConfig.of``); a section field the env does not have is refused, not dropped."""
    import dataclasses

    from sb3_avt.distill.config import DistillGameConfig
    from sb3_avt.envs.config import EnvConfig
    from sb3_avt.selfplay.config import GameConfig

    game = GameConfig(num_distractors=(1, 3), tracker_motion=True, random_obstacles=2, collision="players")
    env = game.env_config(scripted=("target",))
    assert (env.num_distractors, env.tracker_motion, env.random_obstacles, env.collision) == (
        (1, 3),
        True,
        2,
        "players",
    )
    assert (env.observation, env.scripted) == ("state", ("target",))
    student = DistillGameConfig(
        image_size=84, augment_looks="wide", scripted=["target", "distractor"]
    ).env_config()
    assert (student.observation, student.image_size, student.augment_looks) == ("both", 84, "wide")
    assert student.scripted == ("target", "distractor")

    @dataclasses.dataclass(frozen=True)
    class Section:
        scene: str = "simple_room"
        gravity: float = 9.8

    with pytest.raises(TypeError, match="gravity"):
        EnvConfig.of(Section())
