"""The model pool: round trips, refusals (corrupt, missing, wrong space, untrusted), sampling, crashes."""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from sb3_contrib import RecurrentPPO
from stable_baselines3 import PPO
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor

from sb3_avt.common.actors import SB3Actor
from sb3_avt.envs import SingleAgentEnv, parallel_env, state_space
from sb3_avt.pool import zoo as zoo_module
from sb3_avt.selfplay import Zoo, ZooError, register_algorithm, register_class, space_from_json, space_to_json

th.set_num_threads(1)


class StateEnv(gym.Env):
    """A trivial env on the grounded-state space: random observations, zero reward."""

    def __init__(self) -> None:
        self.observation_space = state_space()
        self.action_space = spaces.Discrete(7)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self.observation_space.seed(seed)
        return self.observation_space.sample(), {}

    def step(self, action):
        return self.observation_space.sample(), 0.0, False, False, {}


class FlatExtractor(BaseFeaturesExtractor):
    """A custom features extractor outside the trusted modules (needs register_class)."""

    def __init__(self, observation_space: spaces.Dict, features_dim: int = 8) -> None:
        super().__init__(observation_space, features_dim)
        n = sum(int(np.prod(s.shape)) for s in observation_space.spaces.values())
        self.linear = th.nn.Linear(n, features_dim)

    def forward(self, obs: dict[str, th.Tensor]) -> th.Tensor:
        return self.linear(th.cat([v.flatten(1) for _, v in sorted(obs.items())], dim=1))


class MyPPO(PPO):
    """An algorithm subclass: refused until registered."""


def _ppo(**kwargs) -> PPO:
    kwargs.setdefault("policy_kwargs", dict(net_arch=[8]))
    return PPO("MultiInputPolicy", StateEnv(), n_steps=8, batch_size=8, n_epochs=1, seed=0, **kwargs)


@pytest.fixture(scope="module")
def recurrent() -> RecurrentPPO:
    model = RecurrentPPO(
        "MultiInputLstmPolicy",
        StateEnv(),
        n_steps=8,
        batch_size=8,
        n_epochs=1,
        learning_rate=1e-3,
        seed=0,
        policy_kwargs=dict(lstm_hidden_size=8, net_arch=[8]),
    )
    model.learn(8)  # so the optimizer has state to restore
    return model


@pytest.fixture(scope="module")
def ppo() -> PPO:
    return _ppo()


@pytest.fixture
def zoo(tmp_path: Path) -> Zoo:
    return Zoo.create(tmp_path / "zoo" / "run")


def _obs(n: int, seed: int) -> dict[str, np.ndarray]:
    space = state_space()
    space.seed(seed)
    samples = [space.sample() for _ in range(n)]
    return {k: np.stack([s[k] for s in samples]) for k in space.spaces}


def _same_params(a: th.nn.Module, b: th.nn.Module) -> bool:
    sa, sb = a.state_dict(), b.state_dict()
    return sa.keys() == sb.keys() and all(th.equal(sa[k], sb[k]) for k in sa)


def _rollout(model, steps: int = 4) -> list[np.ndarray]:
    """Deterministic actions and recurrent states over a short sequence (batch of 3)."""
    out, state, start = [], None, np.ones(3, dtype=bool)
    for t in range(steps):
        if hasattr(getattr(model, "policy", model), "lstm_actor"):
            action, state = model.predict(_obs(3, t), state=state, episode_start=start, deterministic=True)
            out += [action, *state]
            start = np.zeros(3, dtype=bool)
        else:
            out.append(model.predict(_obs(3, t), deterministic=True)[0])
    return out


# ----------------------------------------------------------------------------- round trips
@pytest.mark.parametrize("kind", ["recurrent", "ppo"])
def test_round_trip_gives_identical_predictions(zoo: Zoo, kind: str, request: pytest.FixtureRequest) -> None:
    model = request.getfixturevalue(kind)
    entry = zoo.add(
        "target", model, step=50_000, metrics={"ep_rew_mean": np.float32(-1.5), "nan": float("nan")}
    )
    assert entry.step == 50_000 and (zoo.root / entry.file).is_file()
    assert entry.metrics == {"ep_rew_mean": -1.5, "nan": "nan"}
    loaded, policy = zoo.load(entry), zoo.load_policy(entry)
    assert type(loaded) is type(model) and type(policy) is type(model.policy)
    assert _same_params(loaded.policy, model.policy) and _same_params(policy, model.policy)
    assert loaded.n_steps == 8 and loaded.batch_size == 8
    expected = _rollout(model)
    for got in (_rollout(loaded), _rollout(policy)):
        assert all(np.array_equal(a, b) for a, b in zip(expected, got, strict=True))
    saved_opt, loaded_opt = model.policy.optimizer.state_dict(), loaded.policy.optimizer.state_dict()
    assert saved_opt["state"].keys() == loaded_opt["state"].keys()
    for k, v in saved_opt["state"].items():
        assert all(th.equal(v[n], loaded_opt["state"][k][n]) for n in v)
    assert not policy.training


def test_meta_policy_with_fast_recurrent_ppo_round_trips(zoo: Zoo) -> None:
    try:
        from sb3_avt.policies import FastRecurrentPPO, meta_policy_kwargs
    except ImportError:  # pragma: no cover - the policies package is written alongside
        pytest.skip("sb3_avt.policies has no FastRecurrentPPO / meta_policy_kwargs")
    kwargs = meta_policy_kwargs("target")
    kwargs.update(
        lstm_hidden_size=8, features_extractor_kwargs={"hidden_size": 4, "use_tracker_action": True}
    )
    model = FastRecurrentPPO(
        "MultiInputLstmPolicy", StateEnv(), n_steps=8, batch_size=8, policy_kwargs=kwargs
    )
    entry = zoo.add("target", model, step=1, config={"role": "target", "policy_kwargs": kwargs})
    assert entry.algorithm.endswith("FastRecurrentPPO") and entry.config["role"] == "target"
    loaded, policy = zoo.load(entry), zoo.load_policy(entry)
    assert type(loaded) is type(model) and type(policy) is type(model.policy)
    expected = _rollout(model)
    for got in (_rollout(loaded), _rollout(policy)):
        assert all(np.array_equal(a, b) for a, b in zip(expected, got, strict=True))


def test_load_with_env_overrides_and_trains(zoo: Zoo, recurrent: RecurrentPPO) -> None:
    entry = zoo.add("tracker", recurrent, step=8)
    model = zoo.load(entry, env=StateEnv(), learning_rate=5e-4, expect_observation_space=state_space())
    assert model.learning_rate == 5e-4 and model.env is not None
    assert _same_params(model.policy, recurrent.policy)
    model.learn(8)
    assert not _same_params(model.policy, recurrent.policy)


def test_loaded_policy_drives_the_game(zoo: Zoo, ppo: PPO) -> None:
    env = SingleAgentEnv(parallel_env(scripted=("target", "distractor")), "tracker")
    try:
        policy = zoo.load_policy(
            zoo.add("tracker", ppo, step=1), expect_observation_space=env.observation_space
        )
        actor = SB3Actor(policy, deterministic=True)
        obs, _ = env.reset(seed=0)
        actor.reset(["tracker"])
        for _ in range(3):
            action = actor.act({"tracker": obs})["tracker"]
            assert 0 <= action < 7
            obs, *_ = env.step(action)
    finally:
        env.close()


def test_custom_classes_need_registering(zoo: Zoo) -> None:
    kwargs = dict(
        features_extractor_class=FlatExtractor,
        features_extractor_kwargs=dict(features_dim=6),
        net_arch=dict(pi=[8], vf=[4]),
        activation_fn=th.nn.Tanh,
        optimizer_kwargs=dict(betas=(0.8, 0.9)),
    )
    model = _ppo(policy_kwargs=kwargs)
    with pytest.raises(ZooError, match="FlatExtractor.*not allow-listed"):
        zoo.add("target", model, step=1)
    register_class(FlatExtractor)
    entry = zoo.add("target", model, step=1)
    assert entry.policy_kwargs["activation_fn"] == {"__class__": "torch.nn.modules.activation.Tanh"}
    loaded = zoo.load(entry)
    assert loaded.policy_kwargs == kwargs  # classes and the tuple come back as they were
    assert _same_params(loaded.policy, model.policy)

    custom = MyPPO("MultiInputPolicy", StateEnv(), n_steps=8, batch_size=8, policy_kwargs=dict(net_arch=[8]))
    with pytest.raises(ZooError, match="MyPPO.*not allow-listed"):
        zoo.add("target", custom, step=2)
    register_algorithm(MyPPO)
    assert type(zoo.load(zoo.add("target", custom, step=2))) is MyPPO


def test_copy_from_ships_an_entry_byte_for_byte_and_never_replaces(
    tmp_path: Path, zoo: Zoo, ppo: PPO
) -> None:
    scratch = Zoo.create(tmp_path / "scratch")
    entry = scratch.add("tracker", ppo, step=40, metrics={"meta_tracker": True}, config={"a": 1}, run="run-1")
    copied = zoo.copy_from(scratch, entry)
    assert (zoo.root / copied.file).read_bytes() == (scratch.root / entry.file).read_bytes()
    assert copied == entry  # the same record: file name, sha256, run, metrics, config
    assert Zoo.open(zoo.root).get("tracker", 40) == copied and not zoo.verify(raise_errors=False)
    obs = ppo.observation_space.sample()
    assert (
        zoo.load_policy(copied).predict(obs, deterministic=True)[0] == ppo.predict(obs, deterministic=True)[0]
    )
    with pytest.raises(ZooError, match="already lists 'tracker' at step 40"):
        zoo.copy_from(scratch, entry)
    path = scratch.root / entry.file
    path.write_bytes(path.read_bytes()[:-1])
    with pytest.raises(ZooError, match="is corrupt"):
        Zoo.create(tmp_path / "other").copy_from(scratch, entry)
    assert not Zoo.open(tmp_path / "other").entries()


def test_copy_entry_script(tmp_path: Path, zoo: Zoo, ppo: PPO, capsys: pytest.CaptureFixture) -> None:
    import importlib.util

    spec = importlib.util.spec_from_file_location(
        "copy_entry", Path(__file__).parents[1] / "scripts/copy_entry.py"
    )
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    scratch = Zoo.create(tmp_path / "scratch")
    scratch.add("tracker", ppo, step=7)
    args = [str(scratch.root), str(zoo.root), "--role", "tracker", "--step"]
    script.main([*args, "7"])
    assert zoo.get("tracker", 7).sha256 == scratch.get("tracker", 7).sha256
    for bad, why in (("7", "already lists 'tracker' at step 7"), ("8", "8")):
        with pytest.raises(SystemExit) as exit_:
            script.main([*args, bad])
        assert exit_.value.code == 2 and why in capsys.readouterr().err


# ----------------------------------------------------------------------------- refusals
def test_corrupt_file_is_refused(zoo: Zoo, ppo: PPO) -> None:
    entry = zoo.add("target", ppo, step=10)
    path = zoo.root / entry.file
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0xFF
    path.write_bytes(bytes(data))
    for load in (zoo.load, zoo.load_policy):
        with pytest.raises(ZooError, match=rf"{path.name} is corrupt"):
            load(entry)
    assert len(zoo.verify(raise_errors=False)) == 1
    with pytest.raises(ZooError, match="1 bad entries"):
        zoo.verify()


def test_missing_file_is_refused(zoo: Zoo, ppo: PPO) -> None:
    entry = zoo.add("target", ppo, step=10)
    (zoo.root / entry.file).unlink()
    with pytest.raises(ZooError, match=rf"{Path(entry.file).name} listed in .* is missing"):
        zoo.load_policy(entry)
    with pytest.raises(ZooError, match="missing"):
        zoo.verify()


def test_wrong_spaces_are_refused(zoo: Zoo, ppo: PPO) -> None:
    entry = zoo.add("target", ppo, step=10)
    other = spaces.Box(0.0, 1.0, shape=(3,), dtype=np.float32)
    with pytest.raises(ZooError, match=rf"{Path(entry.file).name} has observation space"):
        zoo.load_policy(entry, expect_observation_space=other)
    with pytest.raises(ZooError, match="has action space Discrete\\(7\\), but Discrete\\(5\\)"):
        zoo.load(entry, expect_action_space=spaces.Discrete(5))

    class SmallEnv(StateEnv):
        def __init__(self) -> None:
            super().__init__()
            self.action_space = spaces.Discrete(5)

    with pytest.raises(ZooError, match="is the env's"):
        zoo.load(entry, env=SmallEnv())


def test_a_checkpoint_saved_before_the_pose_bounds_still_loads(zoo: Zoo, ppo: PPO) -> None:
    """Issue 16: the poses got finite bounds; the shipped pools were saved with -inf..inf. A saved
    Box that contains the env's is compatible (the network never reads bounds); narrower is not."""
    from sb3_avt.pool.zoo_format import space_compatible

    bounded = state_space()
    assert np.isfinite(bounded["poses"].low).all() and np.isfinite(bounded["poses"].high).all()
    assert (
        repr(bounded["poses"]) == "Box(-20.0, 20.0, (6, 5), float32)"
    )  # plain: the untrusted reader parses it
    unbounded = spaces.Dict(
        {**bounded.spaces, "poses": spaces.Box(-np.inf, np.inf, bounded["poses"].shape, np.float32)}
    )
    assert space_compatible(unbounded, bounded) and not space_compatible(bounded, unbounded)
    narrow = spaces.Dict(
        {**bounded.spaces, "poses": spaces.Box(-0.5, 0.5, bounded["poses"].shape, np.float32)}
    )
    assert not space_compatible(narrow, bounded)
    assert not space_compatible(spaces.Dict({"poses": unbounded["poses"]}), bounded)  # keys differ

    class OldEnv(StateEnv):
        def __init__(self) -> None:
            super().__init__()
            self.observation_space = unbounded

    old = PPO(
        "MultiInputPolicy",
        OldEnv(),
        n_steps=8,
        batch_size=8,
        n_epochs=1,
        seed=0,
        policy_kwargs={"net_arch": [8]},
    )
    entry = zoo.add("distractor", old, step=30)
    assert space_from_json(entry.observation_space) == unbounded
    model = zoo.load(entry, env=StateEnv(), expect_observation_space=bounded)  # the env of today
    assert model.observation_space == bounded
    policy = zoo.load_policy(entry, expect_observation_space=bounded)
    obs = StateEnv().observation_space.sample()
    np.testing.assert_array_equal(
        policy.predict(obs, deterministic=True)[0], old.predict(obs, deterministic=True)[0]
    )


def test_the_shipped_pool_loads_against_todays_env() -> None:
    shipped = Zoo.open(Path(__file__).parents[1] / "zoo" / "meta")
    entry = next(e for e in shipped.entries("tracker") if e.metrics.get("meta_tracker"))
    model = shipped.load(entry, env=StateEnv(), load_optimizer=False)
    assert model.observation_space == state_space()


def _edit_manifest(zoo: Zoo, **changes) -> None:
    data = json.loads(zoo.manifest_path.read_text())
    for entry in data["entries"]:
        for key, value in changes.items():
            if key == "policy_kwargs":
                entry[key].update(value)
            else:
                entry[key] = value
    zoo.manifest_path.write_text(json.dumps(data))


@pytest.mark.parametrize(
    ("changes", "match"),
    [
        (dict(algorithm="this.Zen"), "algorithm class 'this.Zen' is not allow-listed"),
        (dict(policy="this.Zen"), "policy class 'this.Zen' is not allow-listed"),
        (dict(policy_kwargs={"activation_fn": {"__class__": "this.Zen"}}), "'this.Zen' is not allow-listed"),
        (dict(policy="stable_baselines3.common.vec_env.DummyVecEnv"), "does not name a subclass"),
        (dict(policy_kwargs={"activation_fn": {"__class__": "sb3_avt.envs.Navigator"}}), "does not name"),
    ],
)
def test_untrusted_classes_are_refused_without_import(zoo: Zoo, ppo: PPO, changes: dict, match: str) -> None:
    zoo.add("target", ppo, step=10)
    _edit_manifest(zoo, **changes)
    entry = Zoo(zoo.root).latest("target")
    for load in (zoo.load, zoo.load_policy):
        with pytest.raises(ZooError, match=match):
            load(entry)
    assert "this" not in sys.modules  # refused before any import


def test_open_errors(tmp_path: Path) -> None:
    with pytest.raises(ZooError, match="Zoo.create"):
        Zoo(tmp_path / "nowhere")
    Zoo.create(tmp_path / "a")
    with pytest.raises(ZooError, match="already exists"):
        Zoo.create(tmp_path / "a", exist_ok=False)
    (tmp_path / "a" / "manifest.json").write_text("{not json")
    with pytest.raises(ZooError, match="unreadable"):
        Zoo.open(tmp_path / "a")


def test_bad_arguments_write_nothing(zoo: Zoo, ppo: PPO) -> None:
    with pytest.raises(ZooError, match=r"metrics\['f'\]"):
        zoo.add("target", ppo, step=1, metrics={"f": object()})
    with pytest.raises(ValueError, match="unknown role 'student'"):
        zoo.add("student", ppo, step=1)
    with pytest.raises(ValueError, match="step must be"):
        zoo.add("target", ppo, step=-1)
    with pytest.raises(TypeError, match="SB3 algorithm"):
        zoo.add("target", ppo.policy, step=1)
    assert zoo.entries() == [] and not any((zoo.root / "target").glob("*"))


# ----------------------------------------------------------------------------- sampling
@pytest.fixture
def pool(zoo: Zoo, ppo: PPO) -> Zoo:
    for step in (30, 0, 10, 20):
        zoo.add("target", ppo, step=step)
    return zoo


def _frequencies(zoo: Zoo, strategy: str, seed: int = 0, n: int = 4000, **kwargs) -> dict[int, float]:
    rng = np.random.default_rng(seed)
    steps = [zoo.sample("target", rng, strategy=strategy, **kwargs).step for _ in range(n)]
    return {s: steps.count(s) / n for s in (0, 10, 20, 30)}


def test_sampling_strategies(pool: Zoo) -> None:
    assert [e.step for e in pool.entries("target")] == [0, 10, 20, 30]
    assert pool.latest("target").step == 30
    assert _frequencies(pool, "latest", n=50) == {0: 0.0, 10: 0.0, 20: 0.0, 30: 1.0}
    uniform = _frequencies(pool, "uniform")
    assert all(abs(f - 0.25) < 0.03 for f in uniform.values())
    mostly = _frequencies(pool, "mostly_latest")
    assert abs(mostly[30] - 0.5) < 0.03 and all(abs(mostly[s] - 1 / 6) < 0.03 for s in (0, 10, 20))
    assert _frequencies(pool, "mostly_latest", n=50, p_latest=1.0)[30] == 1.0
    assert _frequencies(pool, "mostly_latest", seed=3) == _frequencies(pool, "mostly_latest", seed=3)


def test_sampling_errors(pool: Zoo) -> None:
    rng = np.random.default_rng(0)
    with pytest.raises(
        ValueError, match=r"unknown strategy 'best'; valid: \['latest', 'uniform', 'mostly_latest'\]"
    ):
        pool.sample("target", rng, strategy="best")
    with pytest.raises(ZooError, match=r"no 'distractor' checkpoints; fill it with zoo.add\('distractor'"):
        pool.sample("distractor", rng)
    with pytest.raises(TypeError, match="Generator"):
        pool.sample("target", np.random.RandomState(0))  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="p_latest"):
        pool.sample("target", rng, p_latest=1.5)


# ----------------------------------------------------------------------------- resume safety
@pytest.mark.parametrize("failing_call", [1, 2])  # 1: moving the checkpoint into place, 2: the manifest
def test_crash_during_add_lists_nothing_new(
    zoo: Zoo, ppo: PPO, monkeypatch: pytest.MonkeyPatch, failing_call: int
) -> None:
    first = zoo.add("target", ppo, step=10)
    before = zoo.manifest_path.read_text()
    real_replace, calls = os.replace, []

    def crashing_replace(src, dst):
        calls.append(dst)
        if len(calls) == failing_call:
            raise OSError("simulated crash")
        real_replace(src, dst)

    monkeypatch.setattr(zoo_module.os, "replace", crashing_replace)
    with pytest.raises(OSError, match="simulated crash"):
        zoo.add("target", ppo, step=20)
    monkeypatch.undo()
    assert zoo.manifest_path.read_text() == before
    reopened = Zoo(zoo.root)
    assert reopened.entries() == [first] and reopened.verify() == []
    assert sorted(p.name for p in (zoo.root / "target").iterdir()) == [Path(first.file).name]
    assert reopened.add("target", ppo, step=20).step == 20


def test_leftovers_of_a_hard_crash_are_ignored_and_cleaned(zoo: Zoo, ppo: PPO) -> None:
    entry = zoo.add("target", ppo, step=10)
    orphan = zoo.root / "target" / "target-0000000020-000000000000.zip"
    orphan.write_bytes((zoo.root / entry.file).read_bytes())
    (zoo.root / "target" / ".tmp-dead.zip").write_bytes(b"partial")
    (zoo.root / ".tmp-dead.json").write_text("{")
    assert zoo.entries() == [entry] and zoo.verify() == []
    assert {p.name for p in zoo.clean()} == {orphan.name, ".tmp-dead.zip", ".tmp-dead.json"}
    assert [p.name for p in (zoo.root / "target").iterdir()] == [Path(entry.file).name]


def test_re_adding_a_step_does_not_duplicate(zoo: Zoo, ppo: PPO) -> None:
    first = zoo.add("target", ppo, step=10, metrics={"run": 1})
    retrained = _ppo(policy_kwargs=dict(net_arch=[8]), learning_rate=1e-2)
    assert zoo.add("target", retrained, step=10, if_exists="skip") == first
    with pytest.raises(ZooError, match="already lists 'target' at step 10"):
        zoo.add("target", retrained, step=10, if_exists="error")
    with th.no_grad():
        next(retrained.policy.parameters()).add_(1.0)
    second = zoo.add("target", retrained, step=10, metrics={"run": 2})
    assert zoo.entries("target") == [second] and second.sha256 != first.sha256
    assert not (zoo.root / first.file).exists()
    assert second.algorithm_kwargs["learning_rate"] == 1e-2
    assert _same_params(zoo.load_policy(second), retrained.policy)
    zoo.remove("target", 10)
    assert zoo.entries() == [] and not (zoo.root / second.file).exists()


def test_other_handles_see_new_entries_and_policies_are_cached(tmp_path: Path, ppo: PPO) -> None:
    writer, reader = Zoo.create(tmp_path / "z"), Zoo(tmp_path / "z", cache_size=1)
    assert reader.entries() == []
    a, b = writer.add("target", ppo, step=1), writer.add("distractor", ppo, step=2)
    assert reader.entries() == [a, b] and len(reader) == 2
    policy = reader.load_policy(a)
    assert reader.load_policy(a) is policy
    reader.load_policy(b)  # evicts a (cache_size=1)
    assert reader.load_policy(a) is not policy


@pytest.mark.parametrize(
    "space",
    [
        state_space(),
        spaces.Box(0, 255, shape=(3, 8, 8), dtype=np.uint8),
        spaces.Box(
            np.array([[-1, 0], [-np.inf, 2]], np.float32), np.array([[1, 1], [np.inf, 3]], np.float32)
        ),
        spaces.Box(-2.0, 2.0, shape=(2,), dtype=np.float64),
        spaces.Discrete(7, start=-3),
        spaces.MultiDiscrete([3, 4]),
        spaces.MultiBinary(5),
        spaces.Tuple([spaces.Discrete(2), spaces.Dict({"x": spaces.Box(-1, 1, (2,))})]),
    ],
)
def test_space_descriptions_round_trip(space: spaces.Space) -> None:
    description = space_to_json(space)
    assert json.loads(json.dumps(description, allow_nan=False)) == description
    assert space_from_json(description) == space
