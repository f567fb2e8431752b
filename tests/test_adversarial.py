"""Adversarial testing: a frozen tracker, learning adversaries, curves over seeds, the entry point."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import torch as th

from sb3_avt.adversarial.trainer import (
    AdversarialConfig,
    AdversarialCurve,
    AdversarialTest,
    aggregate,
    bin_curve,
    curve_grid,
    mean_sem,
    one_per_agent,
    run_seeds,
)
from sb3_avt.adversarial_test import main as adversarial_main
from sb3_avt.common.actors import CallableActor, RandomActor, SB3Actor
from sb3_avt.envs import EnvConfig
from sb3_avt.envs.constants import NUM_ACTIONS
from sb3_avt.envs.observations import TrackerView
from sb3_avt.evaluation.trackers import resolve_tracker, resolve_tracker_spec
from sb3_avt.policies.meta import meta_policy_kwargs
from sb3_avt.pool.zoo import Zoo, ZooError
from sb3_avt.selfplay.algorithm import SelfPlayPPO
from sb3_avt.selfplay.vec_env import FixedOpponents, SelfPlayVecEnv

TINY = [
    "interactions=400",
    "seeds=[0]",
    "phase_interactions=200",
    "num_games=2",
    "max_steps=40",
    "eval_every=100",
    "eval_episodes=2",
    "target.n_steps=16",
    "target.batch_size=32",
    "target.n_epochs=1",
    "distractor.n_steps=16",
    "distractor.batch_size=32",
    "distractor.n_epochs=1",
]


def _tiny(*extra: str) -> AdversarialConfig:
    return AdversarialConfig.from_preset("quick", [*TINY, *extra])


@pytest.fixture(scope="module")
def zoo(tmp_path_factory: pytest.TempPathFactory) -> Zoo:
    """A pool of freshly initialised meta policies: target, distractor and a meta tracker at step 0."""
    zoo = Zoo.create(tmp_path_factory.mktemp("adversarial") / "zoo")
    rng = np.random.default_rng(0)
    opponents = FixedOpponents(
        {r: RandomActor(rng, NUM_ACTIONS) for r in ("tracker", "target", "distractor")}
    )
    env = SelfPlayVecEnv(EnvConfig(num_distractors=1), "target", opponents, num_games=1)
    for k, role in enumerate(("target", "distractor", "tracker")):
        model = SelfPlayPPO(
            "MultiInputLstmPolicy",
            env,
            n_steps=8,
            batch_size=8,
            policy_kwargs=meta_policy_kwargs(role),
            seed=k,
            device="cpu",
        )
        metrics = {"meta_tracker": True} if role == "tracker" else {}
        zoo.add(role, model, 0, metrics=metrics, optimizer=False)
    env.close()
    return zoo


def _params(module: th.nn.Module) -> dict[str, th.Tensor]:
    return {k: v.detach().clone() for k, v in module.state_dict().items()}


def _same(a: dict[str, th.Tensor], b: dict[str, th.Tensor]) -> bool:
    return a.keys() == b.keys() and all(th.equal(a[k], b[k]) for k in a)


def test_tracker_stays_frozen_while_the_adversaries_learn(zoo: Zoo) -> None:
    config = _tiny()
    policy = zoo.load_policy(zoo.latest("tracker"))
    before = _params(policy)
    initial = {r: _params(zoo.load_policy(zoo.latest(r))) for r in ("target", "distractor")}
    test = AdversarialTest(SB3Actor(policy), zoo, config, seed=0)
    try:
        curve = test.run()
        assert _same(_params(policy), before), "the frozen tracker was updated"
        for role in ("target", "distractor"):
            assert not _same(_params(test.models[role].policy), initial[role]), f"the {role} did not learn"
    finally:
        test.close()
    assert curve.phases == [
        {"role": "target", "start": 0, "end": 200},
        {"role": "distractor", "start": 200, "end": 400},
    ]
    assert curve.init == {"target": 0, "distractor": 0}
    grid = curve_grid(config.interactions, config.eval_every)
    assert grid.tolist() == [0, 100, 200, 300, 400]
    x = np.asarray(curve.interactions)
    assert len(x) == len(curve.returns) == len(curve.success) == len(grid) * config.eval_episodes
    assert np.all(np.diff(x) >= 0) and sorted(set(x.tolist())) == grid.tolist()
    assert np.all(np.abs(curve.returns) <= config.max_steps * 2)
    values = bin_curve(curve, grid)
    assert values.shape == (5,) and not np.isnan(values).any()
    # 40-step episodes, 2 games, 100 steps per game and phase: at least 2 finished episodes per game and phase.
    t = np.asarray(curve.train_interactions)
    assert len(t) == len(curve.train_returns) >= 8
    assert np.all(np.diff(t) >= 0) and t[0] > 0 and t[-1] <= config.interactions
    assert curve.wall_s > 0 and curve.eval_s > 0


def test_same_seed_same_curve_and_seeds_differ(zoo: Zoo) -> None:
    config = _tiny("interactions=200", "seeds=[3, 4]")

    def make(seed: int) -> SB3Actor:
        return SB3Actor(zoo.load_policy(zoo.latest("tracker")))

    first = run_seeds(make, zoo, config, progress=False)
    again = run_seeds(make, zoo, config, progress=False)
    assert [c.returns for c in first] == [c.returns for c in again]
    assert [c.train_returns for c in first] == [c.train_returns for c in again]
    assert [c.seed for c in first] == [3, 4] and first[0].returns != first[1].returns


def test_image_tracker_gets_the_camera_while_adversaries_read_the_state(zoo: Zoo) -> None:
    seen: list[tuple[int, ...]] = []

    def tracker(obs: np.ndarray) -> int:
        seen.append(obs.shape)
        return 0

    config = _tiny(
        "interactions=80", "phase_interactions=40", "eval_every=80", "eval_episodes=2", "max_steps=20"
    )
    test = AdversarialTest(CallableActor(tracker), zoo, config, view=TrackerView("image", 32))
    try:
        assert test.envs["target"].observation_space["poses"].shape == (6, 5)
        curve = test.run()
    finally:
        test.close()
    assert seen and set(seen) == {(32, 32, 3)}
    assert len(curve.returns) == 4 and len(curve.train_returns) >= 2


def test_aggregate_mean_and_sem_by_hand() -> None:
    a = AdversarialCurve(seed=0, interactions=[0, 0, 5, 10], returns=[10.0, 20.0, 1.0, 3.0])
    b = AdversarialCurve(seed=1, interactions=[0, 7, 9], returns=[30.0, 5.0, 7.0])
    grid = [0, 5, 10]
    np.testing.assert_allclose(bin_curve(a, grid), [15.0, 1.0, 3.0])
    np.testing.assert_allclose(bin_curve(b, grid), [30.0, np.nan, 6.0])
    s = aggregate([a, b], grid)
    np.testing.assert_allclose(s.mean, [22.5, 1.0, 4.5])
    # SEM = std(ddof=1) / sqrt(n): seeds 15 and 30 -> 10.6066 / 1.4142 = 7.5; 3 and 6 -> 1.5.
    np.testing.assert_allclose(s.sem, [7.5, np.nan, 1.5])
    assert s.n.tolist() == [2, 1, 2]
    row = s.table_row()
    assert row["start"] == {"mean": 22.5, "sem": pytest.approx(7.5), "n": 2}
    assert row["final"] == {"mean": 4.5, "sem": pytest.approx(1.5), "n": 2}
    assert row["drop"] == {"mean": 18.0, "sem": pytest.approx(6.0), "n": 2}  # paired: 12 and 24
    again = type(s).from_dict(json.loads(json.dumps(s.to_dict())))
    np.testing.assert_allclose(again.per_seed, s.per_seed)
    mean, sem, n = mean_sem([4.0, math.nan])
    assert (mean, n) == (4.0, 1) and math.isnan(sem)
    assert curve_grid(25, 10).tolist() == [0, 10, 20, 25]
    assert curve_grid(20, 10).tolist() == [0, 10, 20]


def test_aggregate_and_grid_errors() -> None:
    curve = AdversarialCurve(seed=0, interactions=[1], returns=[1.0])
    with pytest.raises(ValueError, match="at least one curve"):
        aggregate([], [0, 1])
    with pytest.raises(ValueError, match="grid must start at 0"):
        bin_curve(curve, [1, 2])
    with pytest.raises(ValueError, match="increase strictly"):
        bin_curve(curve, [0, 5, 5])
    with pytest.raises(ValueError, match="1 interactions but 2 returns"):
        bin_curve(AdversarialCurve(seed=0, interactions=[1], returns=[1.0, 2.0]), [0, 1])
    with pytest.raises(ValueError, match="must be positive"):
        curve_grid(0, 10)


@pytest.mark.parametrize(
    ("override", "match"),
    [
        ("interactions=0", "interactions=0 invalid"),
        ("eval_episodes=0", "eval_episodes=0 invalid"),
        ("seeds=[]", r"seeds=\[\] invalid"),
        ("seeds=[1, 1]", "distinct"),
        ("order=[tracker]", r"order=\['tracker'\] invalid"),
        ("num_distractors=0", "no distractor to train"),
        ("num_distractors=5", "num_distractors=5 invalid"),
        ("target.learning_rate=0", "target.learning_rate"),
        ("scene=moon", "moon"),
        ("gamma=0.9", "unknown key 'gamma'"),
    ],
)
def test_config_errors(override: str, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        AdversarialConfig.from_preset("quick", [override])


def test_config_presets_and_warning() -> None:
    paper = AdversarialConfig.from_preset("paper")
    assert paper == AdversarialConfig()
    assert (paper.interactions, paper.seeds, paper.num_distractors) == (100_000, (0, 1, 2), 2)
    assert paper.target.learning_rate == paper.distractor.learning_rate == 1e-3
    with pytest.raises(ValueError, match="unknown preset 'huge'.*paper.*quick"):
        AdversarialConfig.from_preset("huge")
    with pytest.warns(UserWarning, match="only its start and end"):
        AdversarialConfig.from_preset("quick", ["interactions=100", "eval_every=500"])
    no_distractors = AdversarialConfig.from_preset("quick", ["num_distractors=0", "order=[target]"])
    assert no_distractors.order == ("target",)


def test_empty_pool_and_bad_tracker_names(tmp_path: Path, zoo: Zoo) -> None:
    empty = Zoo.create(tmp_path / "empty")
    with pytest.raises(ZooError, match="no 'target' and no 'distractor' snapshot.*train_meta"):
        AdversarialTest(RandomActor(np.random.default_rng(0), NUM_ACTIONS), empty, _tiny())
    with pytest.raises(ZooError, match="has no tracker"):
        resolve_tracker("meta", empty)
    with pytest.raises(
        ValueError,
        match="unknown tracker 'teacher'; valid: meta, student, latest, follower, planner, random, csrt",
    ):
        resolve_tracker("teacher", zoo)
    with pytest.raises(ValueError, match="no such file"):
        resolve_tracker(str(tmp_path / "missing.zip"), zoo)
    with pytest.raises(ZooError, match="no full-method student"):
        resolve_tracker("student", zoo)
    with pytest.raises(TypeError, match="must be an Actor"):
        AdversarialTest(lambda obs: 0, zoo, _tiny())  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="view must be a TrackerView"):
        AdversarialTest(RandomActor(np.random.default_rng(0), NUM_ACTIONS), zoo, _tiny(), view="image")  # type: ignore[arg-type]


def test_sb3_zip_tracker_is_resolved(tmp_path: Path, zoo: Zoo) -> None:
    model = zoo.load(zoo.latest("tracker"), load_optimizer=False)
    model.save(tmp_path / "mine.zip")
    tracker = resolve_tracker(str(tmp_path / "mine.zip"), zoo)
    assert (tracker.label, tracker.view) == ("mine", TrackerView())
    assert isinstance(tracker.make(0), SB3Actor)


def test_one_per_agent_keeps_other_agents_memory() -> None:
    class Counter:
        def __init__(self) -> None:
            self.steps = 0

        def reset(self, agents):  # forgets every agent, as the privileged follower does
            self.steps = 0

        def act(self, observations):
            self.steps += 1
            return dict.fromkeys(observations, self.steps)

    actor = one_per_agent(Counter)
    actor.reset(["0:tracker", "1:tracker"])
    actor.act({"0:tracker": None, "1:tracker": None})
    actor.reset(["0:tracker"])
    assert actor.act({"0:tracker": None, "1:tracker": None}) == {"0:tracker": 1, "1:tracker": 2}


def test_two_stage_tracker_is_tested_from_its_tuned_gains(tmp_path: Path, zoo: Zoo) -> None:
    """A passive tracker per game, started on that game's true first box; its gains from the file."""
    from sb3_avt.baselines.box_controller import BoxController, save_gains

    gains = tmp_path / "gains.json"
    with pytest.raises(ValueError, match="no gains file"):
        resolve_tracker("kcf", zoo, gains=gains)
    save_gains(gains, "kcf", BoxController(p_linear=0.5, p_angular=90.0))
    tracker = resolve_tracker("kcf", zoo, gains=gains)
    assert (tracker.label, tracker.view) == ("KCF + box controller", TrackerView("image", 120))
    actor = tracker.make(0)
    assert actor.prototype.controller.p_linear == 0.5
    starts: list[tuple[str, ...]] = []
    observe = actor.observe_game_reset

    def spy(agents, game):
        starts.append(tuple(agents))
        observe(agents, game)

    actor.observe_game_reset = spy  # type: ignore[method-assign]
    config = _tiny(
        "interactions=40", "phase_interactions=40", "eval_every=40", "eval_episodes=2", "max_steps=12"
    )
    test = AdversarialTest(actor, zoo, config, view=TrackerView("image", 120))
    try:
        curve = test.run()
    finally:
        test.close()
    assert len(curve.returns) == 4 and starts  # 2 points x 2 episodes; every game handed its first box over
    assert all(len(a) == 1 for a in starts) and set(actor.trackers) <= {a for s in starts for a in s}


def _meta_and_follower(zoo: Zoo, interactions: int, seeds: tuple[int, ...]) -> list[str]:
    """The command line of a tiny test of the meta tracker and the follower."""
    overrides = [x for o in TINY[2:] for x in ("--set", o)]
    trackers = ["--tracker", "meta", "--tracker", "follower"]
    return [
        *("--preset", "quick", "--zoo", str(zoo.root), *trackers, "--interactions", str(interactions)),
        *("--seeds", *map(str, seeds), "--no-progress", *overrides),
    ]


def test_cli_end_to_end_writes_json_plot_and_readme(tmp_path: Path, zoo: Zoo) -> None:
    out = tmp_path / "results"
    payload = adversarial_main([*_meta_and_follower(zoo, 200, (0, 1)), "--out", str(out)])
    for name in ("adversarial.json", "adversarial.png", "README.md"):
        assert (out / name).stat().st_size > 0
    saved = json.loads((out / "adversarial.json").read_text())  # plain JSON: no NaN
    assert saved == json.loads(json.dumps(payload))
    assert saved["config"]["interactions"] == 200 and saved["config"]["seeds"] == [0, 1]
    assert set(saved["trackers"]) == {"meta tracker", "privileged follower"}
    for result in saved["trackers"].values():
        assert [c["seed"] for c in result["curves"]] == [0, 1]
        assert result["summary"]["grid"] == [0, 100, 200]
        assert result["table"]["start"]["n"] == 2
    readme = (out / "README.md").read_text()
    assert "| meta tracker |" in readme and "| privileged follower |" in readme


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (["--tracker", "teacher"], "unknown tracker 'teacher'"),
        (["--zoo", "no/such/pool"], "no pool at no/such/pool"),
        (["--set", "seeds=[]"], "seeds"),
    ],
)
def test_cli_errors(args: list[str], match: str, zoo: Zoo, capsys: pytest.CaptureFixture) -> None:
    base = ["--preset", "quick", "--zoo", str(zoo.root), "--no-progress"]
    with pytest.raises(SystemExit) as exit_info:
        adversarial_main([*base, *args])
    assert exit_info.value.code == 2
    assert match in capsys.readouterr().err


def test_combine_puts_runs_of_one_config_in_one_plot(tmp_path: Path, zoo: Zoo, capsys) -> None:
    overrides = [x for o in TINY[2:] for x in ("--set", o)]
    common = [
        "--preset",
        "quick",
        "--zoo",
        str(zoo.root),
        "--interactions",
        "200",
        "--seeds",
        "0",
        "--no-progress",
    ]
    adversarial_main([*common, *overrides, "--tracker", "meta", "--out", str(tmp_path / "a")])
    adversarial_main([*common, *overrides, "--tracker", "random", "--out", str(tmp_path / "b")])
    both = adversarial_main(
        ["--combine", str(tmp_path / "a"), str(tmp_path / "b"), "--out", str(tmp_path / "ab")]
    )
    assert set(both["trackers"]) == {"meta tracker", "random"}
    assert (tmp_path / "ab" / "adversarial.png").stat().st_size > 0
    assert "Combined from the runs" in (tmp_path / "ab" / "README.md").read_text()
    with pytest.raises(SystemExit):  # the same tracker twice
        adversarial_main(
            ["--combine", str(tmp_path / "a"), str(tmp_path / "a"), "--out", str(tmp_path / "x")]
        )
    assert "is in two of the runs" in capsys.readouterr().err
    adversarial_main(
        [
            *common,
            *overrides,
            "--set",
            "eval_episodes=3",
            "--tracker",
            "follower",
            "--out",
            str(tmp_path / "c"),
        ]
    )
    with pytest.raises(SystemExit):  # another config: the curves do not compare
        adversarial_main(
            ["--combine", str(tmp_path / "a"), str(tmp_path / "c"), "--out", str(tmp_path / "x")]
        )
    assert "another config" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        adversarial_main(["--combine", str(tmp_path / "nothing"), "--out", str(tmp_path / "x")])
    assert not (tmp_path / "x").exists()


def test_seeds_as_ray_tasks_give_the_local_curves(tmp_path: Path, zoo: Zoo) -> None:
    """``--backend ray``: every seed of every tracker a Ray task that loads the tracker from its
    spec; each seed's curve is the local run's, the payload lists trackers and seeds in order."""
    pytest.importorskip("ray")
    args = _meta_and_follower(zoo, 100, (3, 1))
    local = adversarial_main([*args, "--out", str(tmp_path / "local")])
    remote = adversarial_main([*args, "--out", str(tmp_path / "ray"), "--backend", "ray"])
    assert list(remote["trackers"]) == list(local["trackers"]) == ["meta tracker", "privileged follower"]
    for label, result in local["trackers"].items():
        got = remote["trackers"][label]
        assert [c["seed"] for c in got["curves"]] == [3, 1]
        for mine, theirs in zip(got["curves"], result["curves"], strict=True):
            for key in (
                "interactions",
                "returns",
                "success",
                "train_interactions",
                "train_returns",
                "phases",
            ):
                assert mine[key] == theirs[key], (label, mine["seed"], key)
    saved = json.loads((tmp_path / "ray" / "adversarial.json").read_text())
    assert saved["trackers"].keys() == remote["trackers"].keys() and "--backend ray" in saved["command"]
    import ray

    assert not ray.is_initialized()  # the local instance it started is shut down


def test_a_tracker_spec_loads_the_same_tracker_in_another_process(zoo: Zoo) -> None:
    tracker = resolve_tracker("meta", zoo)
    assert tracker.spec is not None and tracker.spec["zoo"] == zoo.root.resolve().as_posix()
    again = resolve_tracker_spec(json.loads(json.dumps(tracker.spec)))  # plain data
    assert (again.label, again.description, again.view) == (tracker.label, tracker.description, tracker.view)
