"""DAgger learner: flip augmentation, KL(teacher || student), one update lowers the KL."""

from __future__ import annotations

import numpy as np
import pytest
import torch as th
from gymnasium import spaces

from sb3_avt.distill.buffer import WindowBatch
from sb3_avt.distill.learner import DaggerLearner, flip_windows, kl_teacher_student
from sb3_avt.envs.constants import ACTION_NAMES, FLIP_ACTIONS
from sb3_avt.envs.observations import both_space
from sb3_avt.policies.visual import VisualTrackerPolicy

th.set_num_threads(1)

B, T, SIDE = 2, 3, 120
LEFT, RIGHT = ACTION_NAMES.index("left"), ACTION_NAMES.index("right")


def make_batch(seed: int = 0, hidden: int = 8, side: int = SIDE) -> WindowBatch:
    rng = np.random.default_rng(seed)
    starts = np.zeros((B, T), np.float32)
    starts[0, 0] = 1.0  # window 0 begins an episode, window 1 starts mid-episode
    mask = np.ones((B, T), bool)
    mask[1, -1] = False  # padding
    h = rng.normal(size=(B, hidden)).astype(np.float32)
    h[0] = 0.0
    return WindowBatch(
        images=rng.integers(0, 256, (B, T, side, side, 3), dtype=np.uint8),
        teacher_probs=rng.dirichlet(np.ones(7), size=(B, T)).astype(np.float32),
        actions=rng.integers(0, 7, (B, T)),
        student_actions=rng.integers(0, 7, (B, T)),
        mask=mask,
        episode_starts=starts,
        states=(h, -h),
        episode_index=np.arange(B),
        window_index=np.array([0, 3]),
    )


def test_flip_moves_left_to_right_and_twice_is_identity():
    batch = make_batch(hidden=4, side=6)
    flipped = flip_windows(batch, np.array([True, True]))
    p, q = batch.teacher_probs, flipped.teacher_probs
    np.testing.assert_array_equal(q[..., RIGHT], p[..., LEFT])  # "turn left" mass now on "turn right"
    np.testing.assert_array_equal(q[..., LEFT], p[..., RIGHT])
    np.testing.assert_array_equal(q[..., 0], p[..., 0])  # forward is symmetric
    np.testing.assert_array_equal(flipped.images, batch.images[:, :, :, ::-1])
    np.testing.assert_array_equal(flipped.actions, FLIP_ACTIONS[batch.actions])
    twice = flip_windows(flipped, np.array([True, True]))
    np.testing.assert_array_equal(twice.images, batch.images)
    np.testing.assert_array_equal(twice.teacher_probs, batch.teacher_probs)
    np.testing.assert_array_equal(twice.actions, batch.actions)
    # the stored state is not valid for a mirrored history: flipped windows start from zeros
    assert np.all(flipped.episode_starts[:, 0] == 1.0) and np.all(flipped.states[0] == 0.0)
    np.testing.assert_array_equal(batch.states[0][1], -batch.states[1][1])  # the input is untouched


def test_flip_only_chosen_windows_and_burn_in():
    batch = make_batch(hidden=4, side=6)
    out = flip_windows(batch, np.array([False, True]), burn_in=2)
    np.testing.assert_array_equal(out.images[0], batch.images[0])
    np.testing.assert_array_equal(out.states[0][0], batch.states[0][0])
    assert out.mask[1].tolist() == [False, False, False]  # 2 burn-in steps + the padding step
    assert out.mask[0].all()
    start_window = flip_windows(batch, np.array([True, False]), burn_in=2)
    assert start_window.mask[0].all()  # a window that begins an episode needs no burn-in
    with pytest.raises(ValueError, match="flipped"):
        flip_windows(batch, np.array([True]))


def test_kl_is_zero_for_equal_distributions_and_ignores_masked_steps():
    probs = th.tensor([[0.5, 0.5, 0, 0, 0, 0, 0], [0.1, 0.2, 0.3, 0.1, 0.1, 0.1, 0.1]])
    assert kl_teacher_student(probs, probs.clamp_min(1e-30).log(), th.tensor([True, True])) == pytest.approx(
        0.0, abs=1e-6
    )
    uniform = th.full((2, 7), 1 / 7).log()
    expected = float((probs[1] * (probs[1] / (1 / 7)).log()).sum())
    assert float(kl_teacher_student(probs, uniform, th.tensor([False, True]))) == pytest.approx(
        expected, rel=1e-5
    )


def make_student(attention: bool) -> VisualTrackerPolicy:
    th.manual_seed(0)
    return VisualTrackerPolicy(both_space(SIDE), spaces.Discrete(7), lambda _: 1e-3, attention=attention)


@pytest.mark.parametrize("attention", [True, False])
def test_kl_is_zero_when_the_teacher_is_the_student(attention):
    student = make_student(attention)
    learner = DaggerLearner(student)
    batch = make_batch(hidden=student.lstm_actor.hidden_size)
    with th.no_grad():
        batch.teacher_probs[:] = learner.log_probs(batch).exp().reshape(B, T, 7).numpy()
        assert float(learner.loss(batch)) == pytest.approx(0.0, abs=1e-5)


@pytest.mark.parametrize("attention", [True, False])
def test_one_update_lowers_the_kl_on_a_fixed_batch(attention):
    student = make_student(attention)
    learner = DaggerLearner(student, flip_prob=0.0, max_grad_norm=10.0)
    batch = make_batch(hidden=student.lstm_actor.hidden_size)
    batch.teacher_probs[:] = 0.0
    batch.teacher_probs[..., LEFT] = 1.0  # a confident teacher
    with th.no_grad():
        before = float(learner.loss(batch))
    figures = learner.update(batch)
    with th.no_grad():
        after = float(learner.loss(batch))
    assert figures["kl"] == pytest.approx(before, rel=1e-4) and figures["valid_steps"] == B * T - 1
    assert after < before
    assert learner.updates == 1
