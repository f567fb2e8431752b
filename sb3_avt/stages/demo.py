"""The demo episode (``python -m sb3_avt.demo``): the shipped visual student, or the privileged
follower, plays one Nav-x episode in the training room; :func:`run_demo` writes the first-person
video, the top-down plot and the metrics.
"""

from __future__ import annotations

import json
from pathlib import Path

import imageio.v2 as imageio
import numpy as np
import torch as th

from sb3_avt.baselines.follower import PrivilegedFollower
from sb3_avt.common.actors import Actor
from sb3_avt.common.config_io import write_file_atomic
from sb3_avt.envs import parallel_env
from sb3_avt.envs.scenes import get_scene
from sb3_avt.envs.topdown import plot_episode
from sb3_avt.evaluation.trackers import resolve_tracker
from sb3_avt.measure.metrics import EpisodeAccumulator
from sb3_avt.pool.shipped import open_pool

#: The demo's trackers: the pool's distilled student (the default) or the hand-written follower.
TRACKERS = ("student", "follower")


def demo_tracker(kind: str, zoo: str | Path, image_size: int) -> tuple[str, Actor, int]:
    """The demo's tracker: ``(its name, the actor, the image side it reads)``.

    ``student``: the distilled student of the pool ``zoo`` (opened with
    :func:`~sb3_avt.pool.shipped.open_pool`, so ``zoo/meta`` is the installed copy outside a
    clone); ``follower``: the privileged follower at ``image_size``, only when asked for.

    Raises:
        ValueError: an unknown ``kind``; a ``ZooError`` (no pool at ``zoo``, no student in it).
    """
    if kind not in TRACKERS:
        raise ValueError(f"unknown demo tracker {kind!r}; valid: {list(TRACKERS)}")
    if kind == "follower":
        return "privileged follower", PrivilegedFollower(), image_size
    t = resolve_tracker("student", open_pool(zoo))
    return f"student ({t.description})", t.make(0), t.view.image_size


def run_demo(
    out: Path,
    distractors: int = 2,
    seed: int = 0,
    steps: int = 500,
    image_size: int = 120,
    tracker: str = "student",
    zoo: str | Path = "zoo/meta",
    augment: bool = False,
    scene: str = "simple_room",
) -> dict:
    """Run one Nav episode with ``tracker`` (see :func:`demo_tracker`); write the video, plot, metrics.

    ``augment``: random textures and light (the paper's training room); the shipped `cpu`-preset
    student was trained in the plain room, where the Nav-x settings are measured. ``scene``: the
    training room (``simple_room``) or an unseen one (``urban``, ``parking``).

    Raises:
        ValueError: an unknown scene, or ``augment`` in a scene without random looks.
    """
    spec = get_scene(scene)
    if augment and not spec.augmentable:
        raise ValueError(
            f"--augment in scene {scene!r}: only the training room has random looks (simple_room)"
        )
    name, actor, image_size = demo_tracker(tracker, zoo, image_size)
    out.mkdir(parents=True, exist_ok=True)
    env = parallel_env(
        scene=scene,
        num_distractors=distractors,
        observation="both",
        image_size=image_size,
        augment=augment,
        max_steps=steps,
        scripted=("target", "distractor"),
    )
    try:
        obs, _ = env.reset(seed=seed)
        th.manual_seed(seed)  # the student samples its actions: the same seed, the same episode
        actor.reset(["tracker"])
        names = (
            list(env.possible_agents[:1])
            + ["target"]
            + [f"distractor_{j}" for j in range(env.num_distractors)]
        )
        frames = [obs["tracker"]["image"]]
        trajectory = [env.world_poses()]
        acc = EpisodeAccumulator(max_steps=steps, seed=seed)
        while env.agents:
            action = actor.act({"tracker": obs["tracker"]})
            obs, rewards, _, _, infos = env.step(action)
            acc.add(rewards["tracker"], infos["tracker"])
            frames.append(obs["tracker"]["image"])
            trajectory.append(env.world_poses())
        drawn = env.scene
    finally:
        env.close()
    record = acc.record()
    metrics = {
        "tracker": name,
        "setting": f"nav-{distractors}",
        "scene": f"{scene} (augmented)" if augment else scene,
        "seed": seed,
        "AR": round(record.episode_return, 2),
        "EL": record.length,
        "SR": float(record.success),
        "failure": record.failure,
        "distractors_in_view": round(record.distractors_in_view, 3),
        "collisions": record.collisions,
    }
    scale = max(1, 360 // image_size)
    upscaled = [np.kron(f, np.ones((scale, scale, 1), dtype=np.uint8)) for f in frames]
    write_file_atomic(
        out / "first_person.mp4", lambda p: imageio.mimwrite(p, upscaled, fps=10, macro_block_size=8)
    )
    fig = plot_episode(
        drawn,
        np.stack(trajectory),
        names,
        title=f"{name.split(' (')[0]}, Nav-{distractors}, seed {seed}: "
        f"AR {metrics['AR']}, EL {metrics['EL']}, {'success' if record.success else record.failure}",
    )
    write_file_atomic(out / "top_down.png", lambda p: fig.savefig(p, dpi=110, format="png"))
    write_file_atomic(
        out / "metrics.json", lambda p: Path(p).write_text(json.dumps(metrics, indent=2) + "\n")
    )
    return metrics
