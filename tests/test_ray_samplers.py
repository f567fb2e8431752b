"""DAgger samplers as Ray actors (issue 17, item 1): a run finishes, a killed actor is restarted,
nothing of Ray is left behind, and without Ray the option says how to install it."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest

from sb3_avt.distill.__main__ import main
from sb3_avt.distill.config import DistillConfig
from sb3_avt.distill.models import make_student_policy, state_dict_to_numpy
from sb3_avt.envs.observations import both_space

QUICK = {
    "total_steps": 24,
    "checkpoint_every": 12,
    "wandb": "disabled",
    "game.max_steps": 12,
    "game.renderer": "tiny",
    "student.attention": False,
    "sampler.backend": "ray",
    "sampler.num_samplers": 1,
    "sampler.games_per_sampler": 1,
    "learner.batch_size": 2,
    "learner.window": 5,
    "learner.learning_starts": 1,
    "learner.max_updates_per_step": 0.1,
    "learner.min_updates_per_step": 0.0,
    "learner.device": "cpu",
}


def _args(tmp_path, pool, **extra) -> list[str]:
    sets = {**QUICK, "zoo": pool.root, "run_dir": tmp_path / "run", **extra}
    return [x for k, v in sets.items() for x in ("--set", f"{k}={v}")]


def _ray_processes() -> list[str]:
    out = subprocess.run(["ps", "-eo", "pid,args"], capture_output=True, text=True).stdout
    return [line for line in out.splitlines() if "raylet" in line or "gcs_server" in line]


def test_a_distillation_with_ray_samplers_finishes_and_leaves_no_ray_behind(tmp_path, tiny_pool):
    pytest.importorskip("ray")
    entry = main([*_args(tmp_path, tiny_pool), "--no-progress"])
    assert entry.metrics["student"] and entry.metrics["distill_steps"] >= 12
    assert tiny_pool.load_policy(entry, expect_observation_space=both_space(120)) is not None
    import ray

    assert not ray.is_initialized()
    for _ in range(50):  # the local instance's processes exit shortly after shutdown
        if not _ray_processes():
            break
        time.sleep(0.2)
    assert not _ray_processes()


def test_a_killed_sampler_actor_is_restarted_and_collection_goes_on(tiny_pool):
    pytest.importorskip("ray")
    import ray

    from sb3_avt.distill.ray_workers import RaySamplers

    config = DistillConfig.from_preset(
        "quick", [f"{k}={v}" for k, v in {**QUICK, "zoo": tiny_pool.root}.items() if k != "total_steps"]
    )
    params = state_dict_to_numpy(make_student_policy(config))
    samplers = RaySamplers(config, 150, params, seed=3)
    try:
        first = []
        while not first:
            first = samplers.get(timeout=60)
        assert first[0].length >= 1 and first[0].states.flags.writeable  # copied out of the object store
        first[0].states[...] = 0  # the learner's refresh writes into stored states
        pid = ray.get(samplers.actors[0].pid.remote())
        os.kill(pid, signal.SIGKILL)
        again: list = []
        deadline = time.time() + 120
        while not (again and samplers.lost) and time.time() < deadline:
            again = samplers.get(timeout=5)  # (an episode finished before the kill may come first)
        assert again and samplers.lost >= 1  # an episode from the restarted actor
        assert ray.get(samplers.actors[0].pid.remote()) != pid
        assert samplers.publish(params, 50) == 1
    finally:
        samplers.close()
    assert not ray.is_initialized()


def test_without_ray_the_backend_option_says_how_to_install_it(tmp_path, tiny_pool):
    code = (
        "import sys; sys.modules['ray'] = None\n"  # as if Ray were not installed
        "from sb3_avt.distill.__main__ import main\n"
        f"main({_args(tmp_path, tiny_pool)!r})\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert "sampler.backend=ray needs Ray: pip install 'sb3_avt[ray]'" in done.stderr.strip().splitlines()[-1]
    assert not (tmp_path / "run").exists()
    with pytest.raises(ValueError, match="sampler.backend='mpi' invalid; valid: \\['local', 'ray'\\]"):
        DistillConfig.from_preset("quick", ["sampler.backend=mpi"])
    with pytest.raises(ValueError, match="sampler.backend=ray needs sampler.num_samplers >= 1"):
        DistillConfig.from_preset("quick", ["sampler.backend=ray", "sampler.num_samplers=0"])
