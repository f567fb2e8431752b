"""DAgger buffer and beta schedules: compression, round trip, window sampling, stored states, memory."""

from __future__ import annotations

import numpy as np
import pytest
import torch as th

from sb3_avt.distill.beta import ConstantBeta, ExponentialBeta, LinearBeta, make_beta
from sb3_avt.distill.buffer import Episode, EpisodeBuffer, compress_frame, decompress_frames
from sb3_avt.envs import parallel_env

th.set_num_threads(1)

SHAPE = (12, 10, 3)
HIDDEN = 6


def fake_episode(length: int, window: int, tag: int, seed: int = 0) -> Episode:
    """Frames whose every pixel is ``tag`` (episode) and step-coded labels, so windows can be traced."""
    rng = np.random.default_rng(seed)
    frames = [compress_frame(np.full(SHAPE, tag, np.uint8)) for _ in range(length)]
    probs = rng.dirichlet(np.ones(7), size=length).astype(np.float32)
    actions = (np.arange(length) % 7).astype(np.int8)
    starts = np.zeros(length, bool)
    starts[0] = True
    n_windows = -(-length // window)
    states = np.zeros((n_windows, 2, HIDDEN), np.float16)
    states[:, 0] = np.arange(n_windows)[:, None] + tag * 100  # h codes (episode, window)
    states[:, 1] = -states[:, 0]
    states[0] = 0.0  # zeros at the episode start
    return Episode(frames, SHAPE, probs, actions, actions[::-1].copy(), starts, states, window, {"tag": tag})


def test_real_frames_round_trip_and_compress_enough():
    """Rendered frames of the augmented room: lossless, and small enough for 500 x 500 steps in 4 GiB."""
    env = parallel_env(
        observation="both", image_size=120, num_distractors=2, augment=True, scripted=("target", "distractor")
    )
    rng = np.random.default_rng(0)
    frames = []
    for seed in range(2):
        obs, _ = env.reset(seed=seed)
        for _ in range(15):
            frames.append(obs["tracker"]["image"].copy())
            obs, *_ = env.step({"tracker": int(rng.integers(7))})
    env.close()
    frames = np.stack(frames)
    blobs = [compress_frame(f, 1) for f in frames]
    np.testing.assert_array_equal(decompress_frames(blobs, frames.shape[1:]), frames)
    ratio = frames.nbytes / sum(len(b) for b in blobs)
    projected = 500 * 500 * frames[0].nbytes / ratio
    print(f"zlib-1 compression ratio {ratio:.2f}x; 500 x 500 frames: {projected / 2**30:.2f} GiB")
    assert ratio > 2.6 and projected <= 4 * 2**30


def test_episode_checks_its_arrays():
    good = fake_episode(7, 3, 1)
    with pytest.raises(ValueError, match="states"):
        Episode(
            good.frames,
            SHAPE,
            good.teacher_probs,
            good.actions,
            good.actions,
            good.episode_starts,
            good.states[:2],
            3,
        )
    with pytest.raises(ValueError, match="disagree"):
        Episode(
            good.frames,
            SHAPE,
            good.teacher_probs[:5],
            good.actions,
            good.actions,
            good.episode_starts,
            good.states,
            3,
        )
    with pytest.raises(TypeError, match="uint8"):
        compress_frame(np.zeros(SHAPE, np.float32))


def test_windows_never_cross_episodes_and_mask_padding():
    window = 4
    buffer = EpisodeBuffer(capacity=3, window=window)
    for tag, length in enumerate((10, 4, 1, 9), start=1):  # the first one is dropped (capacity 3)
        buffer.add(fake_episode(length, window, tag, seed=tag))
    assert len(buffer) == 3 and buffer.added_episodes == 4 and buffer.num_steps == 14
    batch = buffer.sample(64, np.random.default_rng(0))
    assert batch.images.shape == (64, window, *SHAPE) and batch.states[0].shape == (64, HIDDEN)
    for b in range(64):
        episode = buffer.episodes[batch.episode_index[b]]
        tag = episode.info["tag"]
        k = batch.window_index[b]
        n = min(window, episode.length - k * window)
        assert batch.mask[b].sum() == n and batch.mask[b, :n].all()  # valid prefix, then padding
        assert np.all(batch.images[b, :n] == tag) and np.all(batch.images[b, n:] == 0)  # one episode only
        np.testing.assert_array_equal(
            batch.teacher_probs[b, :n], episode.teacher_probs[k * window : k * window + n]
        )
        np.testing.assert_array_equal(batch.actions[b, :n], episode.actions[k * window : k * window + n])
        assert batch.episode_starts[b, 0] == float(k == 0) and batch.episode_starts[b, 1:].sum() == 0
        # the stored state into the window's first step: zeros at the start, else the coded value
        expected = 0.0 if k == 0 else tag * 100 + k
        assert np.all(batch.states[0][b] == expected) and np.all(batch.states[1][b] == -expected)
    # uniform over episodes, then over window starts: every (episode, window) pair shows up
    pairs = {(int(i), int(k)) for i, k in zip(batch.episode_index, batch.window_index, strict=True)}
    assert pairs == {(0, 0), (1, 0), (2, 0), (2, 1), (2, 2)}


def test_sampling_is_reproducible_and_checked():
    buffer = EpisodeBuffer(capacity=5, window=3)
    with pytest.raises(ValueError, match="empty"):
        buffer.sample(2, np.random.default_rng(0))
    buffer.add(fake_episode(8, 3, 1))
    with pytest.raises(TypeError, match="Generator"):
        buffer.sample(2, 0)
    with pytest.raises(ValueError, match="window"):
        buffer.add(fake_episode(8, 4, 2))
    a, b = (buffer.sample(5, np.random.default_rng(7)) for _ in range(2))
    np.testing.assert_array_equal(a.window_index, b.window_index)
    np.testing.assert_array_equal(a.teacher_probs, b.teacher_probs)


def test_memory_bytes_counts_frames_labels_and_states():
    buffer = EpisodeBuffer(capacity=4, window=5)
    episode = fake_episode(20, 5, 3)
    buffer.add(episode)
    payload = episode.frame_bytes() + episode.teacher_probs.nbytes + episode.states.nbytes
    assert payload < buffer.memory_bytes() < payload + 20 * 64 + 2000  # plus small per-object headers


def test_beta_schedules():
    assert ConstantBeta(0.3)(10**9) == 0.3
    linear = LinearBeta(1.0, 0.0, 100)
    assert [linear(s) for s in (0, 50, 100, 1000)] == [1.0, 0.5, 0.0, 0.0]
    exponential = ExponentialBeta(1.0, 0.5, 10, end=0.1)
    assert exponential(0) == 1.0 and exponential(10) == pytest.approx(0.5) and exponential(1000) == 0.1
    assert make_beta("linear", 1.0, 0.0, 100)(25) == 0.75
    held = make_beta("linear", 1.0, 0.0, 100, hold=50)  # behaviour cloning, then the ramp
    assert [held(s) for s in (0, 49, 50, 75, 150, 10**6)] == [1.0, 1.0, 1.0, 0.75, 0.0, 0.0]
    assert make_beta("constant", 0.2, hold=0) == ConstantBeta(0.2)
    with pytest.raises(ValueError, match="probability"):
        ConstantBeta(1.5)
    with pytest.raises(ValueError, match="unknown beta kind"):
        make_beta("cosine", 1.0)
    with pytest.raises(ValueError, match="step >= 0"):
        linear(-1)
