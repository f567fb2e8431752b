"""DAgger end to end, tiny: the sampler's episodes and labels, stored states, the CLI with --resume, bad input."""

from __future__ import annotations

import json
import multiprocessing
import os
import shutil
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from sb3_contrib import RecurrentPPO

from sb3_avt.distill.__main__ import main
from sb3_avt.distill.beta import ConstantBeta
from sb3_avt.distill.buffer import EpisodeBuffer
from sb3_avt.distill.config import DistillConfig
from sb3_avt.distill.learner import DaggerLearner
from sb3_avt.distill.models import make_student_policy, state_dict_to_numpy, teacher_entry
from sb3_avt.distill.sampler import make_sampler
from sb3_avt.distill.trainer import DaggerTrainer, make_evaluator
from sb3_avt.envs.observations import both_space
from sb3_avt.pool.zoo import Zoo, ZooError

th.set_num_threads(1)

MAX_STEPS, WINDOW = 12, 5


@pytest.fixture(scope="module")
def pool(tiny_pool):
    return tiny_pool


def tiny(tmp_path, pool, **extra) -> list[str]:
    overrides = {
        "zoo": str(pool.root),
        "run_dir": str(tmp_path / "run"),
        "total_steps": 2 * MAX_STEPS,
        "checkpoint_every": MAX_STEPS,
        "log_every": 1,
        "wandb": "disabled",
        "game.max_steps": MAX_STEPS,
        "game.renderer": "tiny",
        "student.attention": False,
        "sampler.num_samplers": 0,
        "sampler.games_per_sampler": 1,
        "learner.batch_size": 2,
        "learner.window": WINDOW,
        "learner.learning_starts": 1,
        "learner.max_updates_per_step": 0.1,
        "learner.min_updates_per_step": 0.0,
        "learner.device": "cpu",
        "eval_every": MAX_STEPS,
        "eval_episodes": 1,
    }
    overrides.update(extra)
    return [item for k, v in overrides.items() for item in ("--set", f"{k}={v}")]


def test_sampler_collects_labelled_episodes_with_the_states_the_student_had(pool):
    config = DistillConfig.from_preset(
        "quick", ["game.max_steps=20", "learner.window=6", "game.renderer=tiny"]
    )
    th.manual_seed(0)
    student = make_student_policy(config)
    sampler = make_sampler(config, pool, teacher_entry(pool), student, seed=3)
    sampler.beta = ConstantBeta(0.5)
    episodes = sampler.collect(min_episodes=2)  # two games, so one call ends at least two episodes
    sampler.close()
    episode = episodes[0]
    n = episode.length
    assert 1 <= n <= 20 and episode.frame_shape == (120, 120, 3)
    assert episode.teacher_probs.shape == (n, 7) and episode.teacher_probs.dtype == np.float32
    np.testing.assert_allclose(episode.teacher_probs.sum(axis=1), 1.0, atol=1e-5)
    assert episode.actions.shape == episode.student_actions.shape == (n,)
    assert episode.episode_starts.tolist() == [True] + [False] * (n - 1)
    assert episode.states.shape == (-(-n // 6), 2, student.lstm_actor.hidden_size)
    assert episode.states.dtype == np.float16 and not episode.states[0].any()
    assert 0.0 < episode.info["student_action_share"] <= 1.0 and episode.info["beta"] == 0.5
    # Re-run the student over the stored frames from zeros: the stored states are the ones it had.
    images = episode.images()
    state = (th.zeros(1, 1, student.lstm_actor.hidden_size),) * 2
    with th.no_grad():
        for t in range(n):
            if t % 6 == 0:
                stored = th.as_tensor(episode.states[t // 6].astype(np.float32))
                np.testing.assert_allclose(stored[0], state[0][0, 0], atol=2e-3, rtol=2e-3)
                np.testing.assert_allclose(stored[1], state[1][0, 0], atol=2e-3, rtol=2e-3)
            obs, _ = student.obs_to_tensor({"image": images[t : t + 1]})
            _, state = student.get_distribution(obs, state, th.tensor([float(t == 0)]))


def test_cli_runs_resumes_and_adds_the_student_to_the_pool(tmp_path, pool, capsys):
    args = tiny(tmp_path, pool)
    entry = main([*args, "--no-progress"])
    assert entry.role == "tracker" and entry.metrics["student"] is True
    assert entry.metrics["teacher_step"] == 150 and entry.step == 150 + entry.metrics["distill_steps"]
    assert pool.load_policy(entry, expect_observation_space=both_space(120)) is not None
    run = tmp_path / "run"
    state = json.loads((run / "state.json").read_text())
    assert state["steps"] >= 2 * MAX_STEPS - MAX_STEPS and state["updates"] >= 1
    assert state["updates"] <= 0.1 * state["steps"] + 1  # the ratio bound
    assert (run / "config.yaml").is_file() and (run / "run.json").is_file() and any((run / "tb").iterdir())
    assert "student:" in capsys.readouterr().out
    checkpoint = Zoo.open(run / "checkpoint").latest("tracker")
    with zipfile.ZipFile(run / "checkpoint" / checkpoint.file) as archive:
        assert "policy.optimizer.pth" in archive.namelist()  # --resume keeps Adam's moments
    with pytest.raises(SystemExit):  # an existing run without --resume is refused
        main([*args, "--no-progress"])
    more = tiny(tmp_path, pool, total_steps=state["steps"] + MAX_STEPS)
    resumed = main([*more, "--no-progress", "--resume"])
    after = json.loads((run / "state.json").read_text())
    assert after["steps"] > state["steps"] and after["updates"] > state["updates"]
    assert resumed.metrics["distill_steps"] == after["steps"]
    assert teacher_entry(pool).step == 150  # a student never becomes the teacher


def test_sampler_processes(tmp_path, pool):
    """One spawned sampler process feeds the learner (the multi-process path)."""
    config = DistillConfig.from_preset(
        "quick", [a for a in tiny(tmp_path, pool, **{"sampler.num_samplers": 1}) if a != "--set"]
    )
    trainer = DaggerTrainer(config, progress=False)
    ingested = []
    original = trainer._ingest
    trainer._ingest = lambda episode, bar: (ingested.append(episode.info), original(episode, bar))
    try:
        entry = trainer.run()
    finally:
        trainer.close()
    assert trainer.steps >= 2 * MAX_STEPS - MAX_STEPS and entry.metrics["student"] is True
    assert ingested and all(info["pid"] != os.getpid() for info in ingested)  # from the sampler process
    assert trainer.learner.updates >= 1
    assert not multiprocessing.active_children()  # the sampler process was ended


def test_bad_input_is_refused_before_sampling(tmp_path, pool, capsys, meta_model):
    with pytest.raises(SystemExit):
        main(tiny(tmp_path, pool, **{"game.image_size": 50}))
    assert "59..512" in capsys.readouterr().err
    empty = Zoo.create(tmp_path / "empty")
    empty.add("tracker", meta_model("tracker", 0), 0, optimizer=False)
    config = DistillConfig.from_preset("quick", [f"zoo={empty.root}", f"run_dir={tmp_path / 'r1'}"])
    with pytest.raises(ZooError, match="no 'target' snapshot"):
        DaggerTrainer(config, progress=False)
    other = Zoo.create(tmp_path / "other")
    cartpole = RecurrentPPO("MlpLstmPolicy", gym.make("CartPole-v1"), n_steps=8, batch_size=8)
    other.add("tracker", cartpole, 0, optimizer=False)
    config = DistillConfig.from_preset("quick", [f"zoo={other.root}", f"run_dir={tmp_path / 'r2'}"])
    with pytest.raises(ZooError, match=r"Discrete\(7\) is the game's"):  # checked before its observations
        DaggerTrainer(config, progress=False)
    with pytest.raises(ZooError, match="no meta tracker"):
        DaggerTrainer(
            DistillConfig.from_preset(
                "quick", [f"zoo={Zoo.create(tmp_path / 'none').root}", f"run_dir={tmp_path / 'r3'}"]
            )
        )
    with pytest.raises(ZooError, match="no pool"):
        DaggerTrainer(
            DistillConfig.from_preset("quick", [f"zoo={tmp_path / 'missing'}", f"run_dir={tmp_path / 'r4'}"])
        )
    for bad in (
        "learner.window=0",
        "sampler.beta.kind=cosine",
        "learner.flip_prob=2",
        "eval_setting=meta-9",
        "learner.adam_eps=0",
        "learner.refresh_every=-1",
        "sampler.beta.hold=-5",
        "student.conv_lstm_kernel=4",
        "student.attention_channels=12",
        "student.conv_lstm_channels=0",
    ):
        with pytest.raises(ValueError):
            DistillConfig.from_preset("quick", [bad])
    assert not (tmp_path / "r1").exists() and not (tmp_path / "r2").exists()  # nothing written


def test_a_failing_sampler_process_reports_its_error(tmp_path, pool):
    from sb3_avt.distill.workers import SamplerError, SamplerProcesses

    config = DistillConfig.from_preset(
        "quick", [f"zoo={tmp_path / 'gone'}", "sampler.num_samplers=1", "student.attention=false"]
    )
    params = state_dict_to_numpy(make_student_policy(config))
    processes = SamplerProcesses(config, teacher_step=150, params=params)
    try:
        with pytest.raises(SamplerError, match="no pool"):
            for _ in range(60):
                processes.get(timeout=1.0)
    finally:
        processes.close()
    assert not any(p.is_alive() for p in processes.processes)


def test_help(capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["--help"])
    assert exit_info.value.code == 0 and "--resume" in capsys.readouterr().out


def test_evaluation_hook(tmp_path, pool):
    config = DistillConfig.from_preset("quick", ["game.max_steps=6", "eval_episodes=1", "game.renderer=tiny"])
    figures = make_evaluator(config)(make_student_policy(config), 0)
    assert set(figures) == {"AR", "EL", "SR"} and 1 <= figures["EL"] <= 6


def test_sampler_runs_twice_the_same(pool):
    config = DistillConfig.from_preset(
        "quick",
        ["game.max_steps=8", "student.attention=false", "game.renderer=tiny", "sampler.games_per_sampler=1"],
    )
    runs = []
    for _ in range(2):
        th.manual_seed(0)  # the pool opponents sample with torch
        zoo = Zoo.open(pool.root)  # its own policy cache, so both runs build (and seed) the same way
        sampler = make_sampler(config, zoo, teacher_entry(zoo), make_student_policy(config), seed=5)
        runs.append(sampler.collect(min_episodes=1)[0])
        sampler.close()
    a, b = runs
    np.testing.assert_array_equal(a.actions, b.actions)
    np.testing.assert_array_equal(a.teacher_probs, b.teacher_probs)
    np.testing.assert_array_equal(a.images(), b.images())


def test_scripted_opponents_ablation_needs_only_the_teacher(tmp_path, meta_model, capsys):
    """The "w/o multi-agent curriculum" ablation: the navigator drives target and distractors."""
    teacher_only = Zoo.create(tmp_path / "teacher_only")
    teacher_only.add("tracker", meta_model("tracker", 0), 7, metrics={"meta_tracker": True}, optimizer=False)
    scripted = {"game.scripted": "[target, distractor]", "eval_every": 0}
    config = DistillConfig.from_preset("quick", tiny(tmp_path, teacher_only, **scripted)[1::2])
    assert config.ablations == ("no_curriculum", "no_attention")  # tiny() drops the attention branch
    assert config.game.env_config().scripted == ("target", "distractor")
    sampler = make_sampler(config, teacher_only, teacher_entry(teacher_only), make_student_policy(config), 1)
    try:
        episode = sampler.collect(min_episodes=1)[0]
        assert sampler.env.games[0].agents == ["tracker"]  # no pool opponent acts
        assert episode.length >= 1 and np.isfinite(episode.teacher_probs).all()
    finally:
        sampler.close()
    out_zoo = tmp_path / "ablations"  # an ablation's student in a pool of its own
    entry = main([*tiny(tmp_path, teacher_only, **scripted, out_zoo=out_zoo), "--no-progress"])
    assert entry.metrics["student"] is True and entry.metrics["ablations"] == [
        "no_curriculum",
        "no_attention",
    ]
    assert (
        Zoo.open(out_zoo).get("tracker", entry.step).metrics["teacher_pool"] == teacher_only.root.as_posix()
    )
    assert [e.step for e in Zoo.open(teacher_only.root).entries("tracker")] == [7]  # left as it was
    with pytest.raises(SystemExit):  # the full method needs the pool's teams
        main([*tiny(tmp_path, teacher_only, run_dir=tmp_path / "full"), "--no-progress"])
    assert "no 'target' snapshot" in capsys.readouterr().err
    with pytest.raises(ValueError, match="scripted roles"):
        DistillConfig.from_preset("quick", ["game.scripted=[tracker]"])


def test_behaviour_cloning_skips_the_student_and_the_refresh_gives_the_states_it_would_have_had(pool):
    """At beta 1 the teacher drives and the student never runs (zero states); the learner's refresh
    then writes the states a step-by-step run of the current student has at every window start."""
    config = DistillConfig.from_preset(
        "cpu",
        [
            "game.max_steps=20",
            "learner.window=6",
            "game.renderer=tiny",
            "sampler.games_per_sampler=2",
            "sampler.navigator_games=1",
            "curriculum=[]",  # the preset's phases have four games
        ]
        + ["student.conv_lstm_channels=4", "student.lstm_hidden_size=16", "sampler.beta.hold=1000"],
    )
    th.manual_seed(0)
    student = make_student_policy(config)
    sampler = make_sampler(config, pool, teacher_entry(pool), student, seed=5)
    assert sampler.beta(999) == 1.0 and sampler.beta(1000) == 1.0 and sampler.beta(30_000) == 0.0
    calls = []
    student.features_extractor.register_forward_pre_hook(lambda *_: calls.append(1))
    episodes = sampler.collect(min_episodes=2)
    sampler.close()
    assert not calls  # no student forward pass while the teacher drives
    for episode in episodes:
        assert np.array_equal(episode.actions, episode.student_actions) and not episode.states.any()
    buffer = EpisodeBuffer(10, 6)
    for episode in episodes:
        buffer.add(episode)
    frames = DaggerLearner(student).refresh_states(buffer, episodes_per_call=1)
    assert frames == sum(6 * (e.num_windows - 1) for e in episodes)
    episode = max(episodes, key=lambda e: e.length)
    assert episode.num_windows > 1
    images = episode.images()
    state = (th.zeros(1, 1, student.lstm_actor.hidden_size),) * 2
    with th.no_grad():
        for t in range(episode.length):
            if t % 6 == 0:
                stored = episode.states[t // 6].astype(np.float32)
                np.testing.assert_allclose(stored[0], state[0][0, 0], atol=2e-3, rtol=2e-3)
                np.testing.assert_allclose(stored[1], state[1][0, 0], atol=2e-3, rtol=2e-3)
            obs, _ = student.obs_to_tensor({"image": images[t : t + 1]})
            _, state = student.get_distribution(obs, state, th.tensor([float(t == 0)]))


def _gone(pid: int) -> bool:
    status = Path(f"/proc/{pid}/status")
    try:
        state = next(line for line in status.read_text().splitlines() if line.startswith("State:"))
    except (FileNotFoundError, StopIteration):
        return True
    return "Z" in state.split()[1]  # exited, waiting to be reaped by whoever adopted it


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="reads /proc")
def test_samplers_exit_when_the_learner_is_killed(tmp_path, pool):
    """A learner killed by a signal sets no stop event: its samplers must notice and exit."""
    overrides = [a for a in tiny(tmp_path, pool, **{"sampler.num_samplers": 1}) if a != "--set"]
    script = (
        "import time\n"
        "from sb3_avt.distill.config import DistillConfig\n"
        "from sb3_avt.distill.models import make_student_policy, state_dict_to_numpy, teacher_entry\n"
        "from sb3_avt.distill.workers import SamplerProcesses\n"
        "from sb3_avt.pool.zoo import Zoo\n"
        f"config = DistillConfig.from_preset('quick', {overrides!r})\n"
        "step = teacher_entry(Zoo.open(config.zoo)).step\n"
        "samplers = SamplerProcesses(config, step, state_dict_to_numpy(make_student_policy(config)))\n"
        "print(samplers.processes[0].pid, flush=True)\n"
        "while not samplers.get(timeout=1.0):\n"
        "    pass\n"
        "print('running', flush=True)\n"
        "time.sleep(600)\n"
    )
    learner = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    try:
        sampler_pid = int(learner.stdout.readline())
        assert learner.stdout.readline().strip() == "running"  # an episode came through
        assert not _gone(sampler_pid)
        learner.kill()
        learner.wait(timeout=10)
        deadline = time.monotonic() + 30
        while not _gone(sampler_pid) and time.monotonic() < deadline:
            time.sleep(0.2)
        assert _gone(sampler_pid), "the sampler process outlived its killed learner"
    finally:
        learner.kill()


def test_navigator_games_play_the_scripted_walkers_beside_pool_teams(pool):
    """``sampler.navigator_games``: the last games' target and distractors are the Nav-x walkers
    (no pool team is drawn for them), the first games' a pool team; episodes say which."""
    config = DistillConfig.from_preset(
        "quick",
        [
            "game.max_steps=8",
            "game.renderer=tiny",
            "sampler.games_per_sampler=3",
            "sampler.navigator_games=2",
        ],
    )
    sampler = make_sampler(config, pool, teacher_entry(pool), make_student_policy(config), seed=3)
    drawn = sampler.env.opponents.drawn
    episodes = sampler.collect(min_episodes=6)
    sampler.close()
    assert [len(g.agents) for g in sampler.env.games][1:] == [1, 1]  # walkers are no PettingZoo agents
    pool_episodes = sum(e.info["navigator"] == 0.0 for e in episodes)
    assert 1 <= pool_episodes < len(episodes) and {e.info["navigator"] for e in episodes} == {0.0, 1.0}
    assert len(drawn) == pool_episodes + 1  # a team at every start of game 0 only (the last restart too)
    with pytest.raises(
        ValueError, match="sampler.navigator_games=4 invalid; valid: 0 to sampler.games_per_sampler=3"
    ):
        DistillConfig.from_preset("quick", ["sampler.games_per_sampler=3", "sampler.navigator_games=4"])


def run_recording_kinds(config: DistillConfig) -> list[tuple[int, float]]:
    """Run ``config`` to the end; ``(steps collected before it, info["navigator"])`` per episode."""
    trainer = DaggerTrainer(config, progress=False)
    seen: list[tuple[int, float]] = []
    ingest = trainer._ingest

    def record(episode, bar):
        seen.append((trainer.steps, episode.info["navigator"]))
        ingest(episode, bar)

    trainer._ingest = record
    trainer.run()
    trainer.close()
    return seen


def test_navigator_games_join_at_navigator_from(tmp_path, pool):
    """The curriculum: pool teams only until ``sampler.navigator_from`` collected steps, then the
    samplers are rebuilt with the navigator games (the buffer keeps the earlier episodes)."""
    args = tiny(
        tmp_path,
        pool,
        total_steps=4 * MAX_STEPS,
        **{
            "sampler.games_per_sampler": 2,
            "sampler.navigator_games": 1,
            "sampler.navigator_from": 2 * MAX_STEPS,
        },
    )
    config = DistillConfig.from_preset("quick", args[1::2])
    assert config.at_step(0).sampler.navigator_games == 0 and config.at_step(2 * MAX_STEPS) is config
    seen = run_recording_kinds(config)
    assert all(kind == 0.0 for before, kind in seen if before < 2 * MAX_STEPS)
    assert any(kind == 1.0 for before, kind in seen if before >= 2 * MAX_STEPS)
    with pytest.raises(ValueError, match="sampler.navigator_from=-1 invalid"):
        DistillConfig.from_preset("quick", ["sampler.navigator_from=-1"])


def test_curriculum_phases_rebuild_the_samplers(tmp_path, pool):
    """``curriculum`` phases change the samplers' games at their ``start``: here the navigator's
    target alone in both games first, then pool teams with one distractor."""
    args = tiny(tmp_path, pool, total_steps=4 * MAX_STEPS, **{"sampler.games_per_sampler": 2})
    phases = f"curriculum=[{{start: 0, navigator_games: 2, num_distractors: 0}}, {{start: {2 * MAX_STEPS}, navigator_games: 0, num_distractors: 1}}]"
    config = DistillConfig.from_preset("quick", [*args[1::2], phases])
    first, second = config.at_step(0), config.at_step(2 * MAX_STEPS)
    assert (first.sampler.navigator_games, first.game.num_distractors) == (2, 0)
    assert (second.sampler.navigator_games, second.game.num_distractors) == (0, 1)
    assert [config.phase(s) for s in (0, 2 * MAX_STEPS - 1, 2 * MAX_STEPS)] == [1, 1, 2]
    seen = run_recording_kinds(config)
    assert {kind for before, kind in seen if before < 2 * MAX_STEPS} == {1.0}
    assert 0.0 in {kind for before, kind in seen if before >= 2 * MAX_STEPS}


@pytest.mark.parametrize(
    ("phases", "message"),
    [
        (
            "[{start: 5}, {start: 5}]",
            r"curriculum starts \[5, 5\] invalid; valid: ints >= 0, strictly increasing",
        ),
        ("[{start: 0, num_distractors: 9}]", r"curriculum\[0\]: num_distractors=9 out of range"),
        ("[{start: 0, navigator_games: 9}]", r"curriculum\[0\].navigator_games=9 invalid; valid: 0 to"),
        (
            "[{start: 0, random_obstacles: 9}]",
            r"curriculum\[0\]: random_obstacles=9 invalid; valid: an int or a \(low, high\) range within 0..8",
        ),
    ],
)
def test_curriculum_rejects_bad_phases(phases, message):
    with pytest.raises(ValueError, match=message):
        DistillConfig.from_preset("quick", [f"curriculum={phases}"])


def test_wide_looks_reach_the_games_and_bad_values_are_refused():
    config = DistillConfig.from_preset("cpu", ["game.augment_looks=wide"])
    phase = config.at_step(config.curriculum[-1].start)
    assert phase.game.env_config().augment_looks == "wide"
    assert DistillConfig.from_preset("cpu").game.env_config().augment_looks == "scene"  # as before
    with pytest.raises(ValueError, match=r"augment_looks='all' invalid; valid: \['scene', 'wide'\]"):
        DistillConfig.from_preset("cpu", ["game.augment_looks=all"])


def test_a_phase_adds_random_obstacles_and_the_next_takes_them_away():
    config = DistillConfig.from_preset(
        "quick",
        ["curriculum=[{start: 0}, {start: 100, random_obstacles: 4}, {start: 200, random_obstacles: 0}]"],
    )
    assert [config.at_step(s).game.env_config().random_obstacles for s in (0, 150, 250)] == [0, 4, 0]


def test_init_student_starts_from_a_pool_students_parameters(tmp_path, pool):
    root = tmp_path / "pool"
    shutil.copytree(pool.root, root)
    first = main([*tiny(tmp_path / "a", pool, zoo=str(root)), "--no-progress"])
    source = Zoo.open(root).load_policy(first).state_dict()

    def config(name: str, init: int, **extra) -> DistillConfig:
        args = tiny(tmp_path / name, pool, zoo=str(root), init_student=init, **extra)
        return DistillConfig.from_preset("quick", args[1::2])

    with pytest.raises(ZooError, match="not a distilled student"):
        DaggerTrainer(config("b", 150), progress=False)  # the teacher
    with pytest.raises(ValueError, match=f"init_student={first.step}: parameter"):
        DaggerTrainer(config("c", first.step, **{"student.attention": True}), progress=False)
    assert not (tmp_path / "b").exists() and not (tmp_path / "c").exists()  # refused before writing
    trainer = DaggerTrainer(config("d", first.step), progress=False)
    try:
        start = trainer.checkpoints.latest("tracker")  # the run's step-0 checkpoint
        params = trainer.checkpoints.load_policy(start).state_dict()
        assert start.step == 0 and params.keys() == source.keys()
        assert all(th.equal(params[k], source[k]) for k in source)
        assert trainer.learner.updates == 0 and trainer.steps == 0
    finally:
        trainer.close()
