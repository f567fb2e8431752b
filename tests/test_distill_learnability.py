"""The learnability guard: the student must fit a fixed teacher-labelled problem well below the
action-frequency KL within a bounded number of updates, with the ``cpu`` preset's learner settings.

The problem (tests/bar_problem.py) is made, not loaded: episodes of first-person-like frames (a
backdrop of one random colour per episode with pixel noise, the target as a red bar and a
look-alike blue bar drifting across the view) labelled by a teacher that turns towards the red bar
(left / forward / right by where it stands), with entropy like the meta tracker's. A student that only learns the action frequencies (the plateau the CPU pilot sat
on, issue 12) stays at the "marginal" KL; one that reads where the target is gets far below it.
If a change breaks learning (the data path, the loss, the flip, the optimizer), this test fails.

The student's held-out KL sits on the plateau for a while, then falls within about 150 updates to
a tenth of it; when the fall starts depends on the seed and on the processor (oneDNN and MKL take
other kernels on AVX-512 and AVX2 machines, so a seeded run follows another path). Measured on a
2-core AMD EPYC (issue 37; BENCHMARKS.md, "The learnability guard on two kernel sets") over six
seeds, one and two torch threads, AVX-512 and AVX2 kernels (``ATEN_CPU_CAPABILITY=avx2
MKL_ENABLE_INSTRUCTIONS=AVX2 ONEDNN_MAX_CPU_ISA=AVX2``): the first check below the bar came between
update 200 and 550 (the old budget of 300 updates passed 11 of 20 runs; seed 0 sat at 0.34 and 0.40
of the plateau), and from update 600 on no run was above 0.107 of it. So the guard gives
``MAX_UPDATES`` (1,000) and stops at the first check below the bar, and the bar (0.35) is 3.3x the
worst KL measured after the fall. The broken student below (labels shuffled against the frames
across the whole training set, so the frames say nothing about the label) stayed at 0.92 to 1.16
of the plateau through 1,000 updates in four runs (2.6x the bar or more).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import torch as th
from bar_problem import TINY, WINDOW, make_episode, marginal_kl  # tests/bar_problem.py

from sb3_avt.distill.buffer import Episode, EpisodeBuffer
from sb3_avt.distill.config import DistillConfig
from sb3_avt.distill.learner import DaggerLearner, kl_teacher_student
from sb3_avt.distill.models import make_student

th.set_num_threads(1)

LENGTH = 48
#: The guard's budget and bar (a fraction of the action-frequency KL); see the module docstring.
MAX_UPDATES, CHECK_EVERY, BAR = 1000, 50, 0.35


def held_out_kl(learner: DaggerLearner, buffer: EpisodeBuffer) -> float:
    """The student's KL over every window of ``buffer``, run from each episode's start."""
    total, steps = 0.0, 0
    for i, episode in enumerate(buffer.episodes):
        n = episode.num_windows
        batch = buffer.windows(np.full(n, i), np.arange(n))
        with th.no_grad():
            h = c = th.zeros(1, 1, batch.states[0].shape[1])
            for k in range(n):  # window by window, carrying the state (a whole-episode rollout)
                images = th.as_tensor(batch.images[k])
                starts = th.as_tensor(batch.episode_starts[k])
                dist, (h, c) = learner.student.get_distribution({"image": images}, (h, c), starts)
                mask = th.as_tensor(batch.mask[k])
                probs = th.as_tensor(batch.teacher_probs[k])
                total += float(kl_teacher_student(probs, dist.distribution.logits, mask)) * int(mask.sum())
                steps += int(mask.sum())
    return total / steps


def shuffle_labels(episodes: list[Episode], rng: np.random.Generator) -> list[Episode]:
    """``episodes`` with their labels permuted across all of them: no frame tells which label is its.

    Across episodes, not within each: a permutation within an episode keeps the episode's mix of
    labels, which its frames do predict (where the target mostly stands), and a student learns that
    mix to about half the action-frequency KL.
    """
    order = rng.permutation(sum(e.length for e in episodes))
    probs = np.concatenate([e.teacher_probs for e in episodes])[order]
    actions = np.concatenate([e.actions for e in episodes])[order]
    shuffled, start = [], 0
    for e in episodes:
        stop = start + e.length
        shuffled.append(
            replace(
                e,
                teacher_probs=probs[start:stop],
                actions=actions[start:stop],
                student_actions=actions[start:stop].copy(),
            )
        )
        start = stop
    return shuffled


def fit(seed: int, shuffled: bool = False) -> tuple[float, int, float]:
    """Train the ``cpu``-preset student on the fixed problem until its held-out KL is below the bar.

    Returns the last held-out KL, the updates it took (``MAX_UPDATES`` if it never got below) and
    the action-frequency KL. ``shuffled`` trains on labels shuffled against the frames.
    """
    config = DistillConfig.from_preset("cpu", TINY)
    model = make_student(config, "cpu", seed=seed)
    student = model.policy
    assert student.optimizer.defaults["eps"] == pytest.approx(1e-8)
    assert student.optimizer.param_groups[0]["lr"] == pytest.approx(1e-3)
    hidden = student.lstm_actor.hidden_size
    train, held_out = EpisodeBuffer(64, WINDOW), EpisodeBuffer(64, WINDOW)
    rng = np.random.default_rng(seed)
    episodes = [make_episode(rng, hidden, LENGTH) for _ in range(24)]
    for episode in shuffle_labels(episodes, rng) if shuffled else episodes:
        train.add(episode)
    for _ in range(8):
        held_out.add(make_episode(rng, hidden, LENGTH))
    plateau = marginal_kl(held_out)
    learner = DaggerLearner(
        student, flip_prob=config.learner.flip_prob, max_grad_norm=config.learner.max_grad_norm
    )
    assert held_out_kl(learner, held_out) > 0.9 * plateau  # an untrained student knows nothing
    draw = np.random.default_rng(seed + 1)
    for update in range(1, MAX_UPDATES + 1):
        learner.update(train.sample(16, draw), draw)
        if update % CHECK_EVERY == 0:
            learner.refresh_states(train)
            kl = held_out_kl(learner, held_out)
            if kl < BAR * plateau:
                break
    return kl, update, plateau


def test_the_student_fits_a_fixed_teacher_problem_far_below_the_action_frequency_kl():
    kl, update, plateau = fit(seed=0)
    assert kl < BAR * plateau, (
        f"held-out KL {kl:.3f} after {update} updates; action-frequency KL {plateau:.3f}, bar {BAR * plateau:.3f}"
    )


def test_a_student_whose_frames_say_nothing_about_its_labels_stays_above_the_bar():
    kl, update, plateau = fit(seed=0, shuffled=True)
    assert update == MAX_UPDATES and kl > BAR * plateau, (
        f"a student trained on shuffled labels reached KL {kl:.3f} after {update} updates, below the "
        f"bar {BAR * plateau:.3f}: the guard no longer tells learning from the action frequencies"
    )
