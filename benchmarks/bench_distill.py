"""DAgger distillation (SPEC section 5): sampler and learner throughput, buffer memory, paper-budget projection.

Everything runs in one process with one torch thread, on the paper config (``distill_paper.yaml``:
120x120 augmented room, 2 distractors drawn from the pool each episode, the student's sampled action
executed, the pool's fine-tuned meta tracker labelling every step from the grounded state):

1. sampler: one :class:`~sb3_avt.distill.sampler.DaggerSampler` (one game, as each of the paper's 4
   sampler processes), env steps/s after a warm-up, episode resets included; and the split of a
   step into rendering, the rest of the env step (physics, rays, reward, resets), the opponents'
   forward calls, the student's forward, the teacher's forward and the rest (frame compression,
   action sampling, recording), timed by wrapping those calls on the sampler's own instances;
2. learner: :meth:`DaggerLearner.update` on batches of ``--batch-size`` windows of 25 steps drawn
   from a small buffer of real episodes (a short sampler run with ``--fill-episode-steps``-step
   episodes), in sequence-steps/s; batch assembly (``EpisodeBuffer.sample``, which decompresses
   the frames) is timed apart, as it stays on the CPU even with a GPU learner;
3. buffer memory: compressed bytes per frame on the real frames of those episodes, then an
   :class:`EpisodeBuffer` of 500 episodes x 500 steps built from copies of the real compressed
   frames, labels and stored states (every frame its own ``bytes`` object), with its
   ``memory_bytes()`` and the growth of the process RSS (from a baseline taken after handing the
   heap's free pages back to the OS), against the raw uint8 size;
4. the projected wall time of the paper budget from the measured rates (see :func:`project`).

Usage:
    python benchmarks/bench_distill.py [--steps 300] [--updates 3] [--repeats 3] [--quick]
    python benchmarks/bench_distill.py --preset cpu --set sampler.beta.hold=0 --set sampler.beta.start=0
"""

from __future__ import annotations

import argparse
import contextlib
import ctypes
import gc
import math
import statistics
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import torch as th

from sb3_avt.common.cli import add_config_arguments
from sb3_avt.common.machine import describe_cpu
from sb3_avt.common.torch_setup import configure_torch
from sb3_avt.distill.buffer import Episode, EpisodeBuffer
from sb3_avt.distill.config import DistillConfig
from sb3_avt.distill.learner import DaggerLearner
from sb3_avt.distill.models import make_student, make_student_policy, teacher_entry
from sb3_avt.distill.sampler import DaggerSampler, make_sampler
from sb3_avt.pool.zoo import Entry, Zoo

#: Parts of a sampler step, in the order printed; ``env`` excludes ``render`` and ``opponents``.
PARTS = ("render", "env", "opponents", "student", "teacher", "other")
GIB = 2**30


# -- sampler ---------------------------------------------------------------------------------------
def _now() -> np.ndarray:
    """Wall-clock and process CPU time, ``[perf_counter, process_time]``: on a loaded machine the
    wall time of a piece of work includes waiting for a core, its CPU time does not."""
    return np.array([time.perf_counter(), time.process_time()])


@dataclass
class SamplerTiming:
    """Figures of ``steps`` sampler steps (one game: one env step per sampler step).

    ``total`` and every ``parts`` value are ``[wall s, CPU s]``.
    """

    steps: int
    total: np.ndarray
    parts: dict[str, np.ndarray]

    def steps_per_s(self, cpu: bool = False) -> float:
        return self.steps / self.total[int(cpu)]

    def ms_per_step(self, part: str, cpu: bool = False) -> float:
        return 1e3 * self.parts[part][int(cpu)] / self.steps


class _PartTimer:
    """Sums the wall and CPU time of the sampler's pieces by wrapping them on its own instances."""

    def __init__(self, sampler: DaggerSampler) -> None:
        self.seconds = {k: np.zeros(2) for k in ("render", "env_all", "opponents", "student", "teacher")}
        probs = sampler._probs

        def timed_probs(policy: Any, obs: dict[str, np.ndarray], states: Any) -> Any:
            start = _now()
            try:
                return probs(policy, obs, states)
            finally:
                self.seconds["teacher" if policy is sampler.teacher else "student"] += _now() - start

        sampler._probs = timed_probs  # type: ignore[method-assign]
        env = sampler.env
        env.step_wait = self._wrap(env.step_wait, "env_all")  # type: ignore[method-assign]
        env._act_batched = self._wrap(env._act_batched, "opponents")  # type: ignore[method-assign]
        for game in env.games:
            game.world.render = self._wrap(game.world.render, "render")  # type: ignore[method-assign]

    def _wrap(self, fn: Callable[..., Any], key: str) -> Callable[..., Any]:
        def timed(*args: Any, **kwargs: Any) -> Any:
            start = _now()
            try:
                return fn(*args, **kwargs)
            finally:
                self.seconds[key] += _now() - start

        return timed

    def reset(self) -> None:
        for value in self.seconds.values():
            value[:] = 0.0

    def parts(self, total: np.ndarray) -> dict[str, np.ndarray]:
        s = self.seconds
        return {
            "render": s["render"].copy(),
            "env": s["env_all"] - s["render"] - s["opponents"],
            "opponents": s["opponents"].copy(),
            "student": s["student"].copy(),
            "teacher": s["teacher"].copy(),
            "other": total - s["env_all"] - s["student"] - s["teacher"],
        }


def build_sampler(config: DistillConfig, zoo: Zoo, teacher: Entry, seed: int) -> DaggerSampler:
    """A sampler as a sampler process builds it: a fresh student in eval mode on the CPU."""
    th.manual_seed(seed)
    student = make_student_policy(config, "cpu")
    student.set_training_mode(False)
    return make_sampler(config, zoo, teacher, student, seed)


def bench_sampler(
    config: DistillConfig, zoo: Zoo, teacher: Entry, steps: int, warmup: int, repeats: int, seed: int
) -> list[SamplerTiming]:
    """``repeats`` consecutive blocks of ``steps`` steps of one sampler, after ``warmup`` steps."""
    sampler = build_sampler(config, zoo, teacher, seed)
    timer = _PartTimer(sampler)
    try:
        for _ in range(warmup):
            sampler.step()
        timings = []
        for _ in range(repeats):
            timer.reset()
            start = _now()
            for _ in range(steps):
                sampler.step()
            total = _now() - start
            timings.append(SamplerTiming(steps * sampler.env.num_envs, total, timer.parts(total)))
    finally:
        sampler.close()
    return timings


def collect_episodes(
    config: DistillConfig, zoo: Zoo, teacher: Entry, episodes: int, episode_steps: int, seed: int
) -> list[Episode]:
    """``episodes`` real episodes of at most ``episode_steps`` steps (the paper config otherwise)."""
    short = replace(config, game=replace(config.game, max_steps=episode_steps))
    sampler = build_sampler(short, zoo, teacher, seed)
    try:
        return sampler.collect(min_episodes=episodes)
    finally:
        sampler.close()


# -- learner ---------------------------------------------------------------------------------------
@dataclass
class LearnerTiming:
    """Figures of ``updates`` learner updates on ``batch_size`` x ``window`` batches.

    ``sample`` (batch assembly) and ``update`` are ``[wall s, CPU s]``.
    """

    updates: int
    batch_size: int
    window: int
    sample: np.ndarray
    update: np.ndarray

    @property
    def seq_steps(self) -> int:
        return self.updates * self.batch_size * self.window

    def seq_steps_per_s(self, cpu: bool = False, with_batching: bool = False) -> float:
        """Sequence-steps/s of ``update`` (forward, KL, backward, Adam), with or without batch
        assembly (``EpisodeBuffer.sample``: decompression and padding)."""
        seconds = self.update[int(cpu)] + (self.sample[int(cpu)] if with_batching else 0.0)
        return self.seq_steps / seconds

    def s_per_update(self, cpu: bool = False) -> float:
        return self.update[int(cpu)] / self.updates

    def ms_per_batch(self, cpu: bool = False) -> float:
        return 1e3 * self.sample[int(cpu)] / self.updates


def bench_learner(
    config: DistillConfig, buffer: EpisodeBuffer, batch_size: int, updates: int, repeats: int, seed: int
) -> list[LearnerTiming]:
    """``repeats`` blocks of ``updates`` updates (after one warm-up update), a fresh student with Adam."""
    lr = config.learner
    model = make_student(config, "cpu", seed=seed)
    learner = DaggerLearner(model.policy, lr.flip_prob, lr.flip_burn_in, lr.max_grad_norm)  # type: ignore[arg-type]
    rng = np.random.default_rng(seed)
    learner.update(buffer.sample(batch_size, rng), rng)
    timings = []
    for _ in range(repeats):
        sample, update = np.zeros(2), np.zeros(2)
        for _ in range(updates):
            start = _now()
            batch = buffer.sample(batch_size, rng)
            middle = _now()
            learner.update(batch, rng)
            sample += middle - start
            update += _now() - middle
        timings.append(LearnerTiming(updates, batch_size, buffer.window, sample, update))
    return timings


# -- buffer memory ---------------------------------------------------------------------------------
def rss_bytes() -> int:
    """The process's resident set size (psutil if installed, else ``/proc/self/status``)."""
    try:
        import psutil
    except ImportError:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) * 1024
        raise RuntimeError("no psutil and no VmRSS in /proc/self/status: cannot read the RSS") from None
    return int(psutil.Process().memory_info().rss)


def release_free_heap() -> None:
    """Collect garbage and hand the heap's free pages back to the OS (glibc ``malloc_trim``), so
    that a later RSS growth counts new memory, not pages freed earlier and reused."""
    gc.collect()
    with contextlib.suppress(OSError, AttributeError):  # not glibc: the growth may then undercount
        ctypes.CDLL("libc.so.6").malloc_trim(0)


@dataclass
class BufferMemory:
    """A full buffer's memory against the raw frames."""

    episodes: int
    steps_per_episode: int
    frame_shape: tuple[int, int, int]
    real_frames: int
    real_episodes: int
    bytes_per_frame: float
    bytes_per_frame_episodes: list[float]
    memory_bytes: int
    frame_bytes: int
    rss_growth: int
    build_s: float

    @property
    def raw_bytes(self) -> int:
        return self.episodes * self.steps_per_episode * math.prod(self.frame_shape)

    @property
    def compression(self) -> float:
        return math.prod(self.frame_shape) / self.bytes_per_frame


def synthetic_buffer(
    real: Sequence[Episode], episodes: int, steps_per_episode: int, window: int
) -> EpisodeBuffer:
    """A buffer of ``episodes`` episodes of ``steps_per_episode`` steps made of copies of ``real``'s
    compressed frames, teacher labels, actions and stored states, cycled in order."""
    frames = [b for e in real for b in e.frames]
    probs = np.concatenate([e.teacher_probs for e in real])
    actions = np.concatenate([e.actions for e in real])
    student_actions = np.concatenate([e.student_actions for e in real])
    states = np.concatenate([e.states for e in real])
    n_windows = -(-steps_per_episode // window)
    starts = np.zeros(steps_per_episode, dtype=bool)
    starts[0] = True
    buffer = EpisodeBuffer(episodes, window)
    for i in range(episodes):
        steps = (i * steps_per_episode + np.arange(steps_per_episode)) % len(frames)
        windows = (i * n_windows + np.arange(n_windows)) % len(states)
        buffer.add(
            Episode(
                # bytes(memoryview(b)) copies: a buffer of 250,000 references to 1,000 frames would
                # count the same memory_bytes() but not grow the RSS.
                frames=[bytes(memoryview(frames[t])) for t in steps],
                frame_shape=real[0].frame_shape,
                teacher_probs=probs[steps],  # fancy indexing: fresh arrays
                actions=actions[steps],
                student_actions=student_actions[steps],
                episode_starts=starts.copy(),
                states=states[windows],
                window=window,
            )
        )
    return buffer


def bench_buffer_memory(
    real: Sequence[Episode], episodes: int, steps_per_episode: int, window: int
) -> BufferMemory:
    """Bytes per real frame, then a full synthetic buffer's ``memory_bytes()`` and RSS growth."""
    sizes = [len(b) for e in real for b in e.frames]
    release_free_heap()
    before = rss_bytes()
    start = time.perf_counter()
    buffer = synthetic_buffer(real, episodes, steps_per_episode, window)
    build_s = time.perf_counter() - start
    gc.collect()
    growth = rss_bytes() - before
    result = BufferMemory(
        episodes=len(buffer),
        steps_per_episode=steps_per_episode,
        frame_shape=real[0].frame_shape,
        real_frames=len(sizes),
        real_episodes=len(real),
        bytes_per_frame=float(np.mean(sizes)),
        bytes_per_frame_episodes=[e.frame_bytes() / e.length for e in real],
        memory_bytes=buffer.memory_bytes(),
        frame_bytes=sum(e.frame_bytes() for e in buffer.episodes),
        rss_growth=growth,
        build_s=build_s,
    )
    del buffer
    gc.collect()
    return result


# -- projection ------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Projection:
    """Lower bounds on the wall time of a distillation run (see :func:`project`); seconds.

    Attributes:
        sampler_cpu_s: CPU-seconds of sampling, all samplers together.
        min_updates, max_updates: the learner updates the ratio bounds allow.
        cpu_wall_min_s, cpu_wall_max_s: CPU learner, at the least and the most updates.
        gpu_wall_s: GPU learner (at ``max_updates``; only batch assembly stays on the CPU).
        gpu_student_wall_s: also the samplers' student forward on the GPU.
        needed_steps_per_s: aggregate sampler rate that would fit ``budget_s``.
    """

    total_steps: int
    cores: int
    num_samplers: int
    budget_s: float
    sampler_cpu_s: float
    min_updates: int
    max_updates: int
    cpu_wall_min_s: float
    cpu_wall_max_s: float
    gpu_wall_s: float
    gpu_student_wall_s: float
    needed_steps_per_s: float


def project(
    total_steps: int,
    min_updates_per_step: float,
    max_updates_per_step: float,
    step_s: float,
    update_s: float,
    batch_s: float,
    student_step_s: float,
    cores: int,
    num_samplers: int,
    budget_s: float = 4 * 3600.0,
) -> Projection:
    """Wall time of ``total_steps`` collected steps from per-step and per-update costs.

    Every process is single-threaded and the work is packed perfectly onto ``cores`` cores (no
    other jobs, no inter-process cost), so each figure is a lower bound:

    - samplers: ``total_steps * step_s`` CPU-seconds, spread over ``min(cores, num_samplers)`` cores;
    - CPU learner: each update costs ``update_s + batch_s`` on one thread; the trainer guarantees at
      least ``min_updates_per_step * steps`` updates (a slower learner blocks the samplers) and at most
      ``max_updates_per_step * steps``; wall = max(all CPU-seconds / cores, learner thread alone,
      samplers alone);
    - GPU learner: the update runs on the GPU (its time is not measured here and assumed to keep up),
      the learner is then fast and sits at the maximum; only ``batch_s`` per update stays on the CPU;
    - GPU student in the samplers as well: ``student_step_s`` leaves each step's CPU cost.

    Args:
        total_steps: env steps to collect.
        min_updates_per_step, max_updates_per_step: the trainer's ratio bounds.
        step_s: CPU-seconds of one sampler step (one game).
        update_s: CPU-seconds of one learner update (forward, backward, Adam).
        batch_s: CPU-seconds of assembling one batch (sampling and decompressing windows).
        student_step_s: the part of ``step_s`` spent in the student's forward.
        cores: CPU cores.
        num_samplers: sampler processes.
        budget_s: the wall-time budget the needed rate is computed for.
    """
    if total_steps < 1 or cores < 1 or num_samplers < 1:
        raise ValueError(
            f"total_steps={total_steps}, cores={cores}, num_samplers={num_samplers} must be >= 1"
        )
    if not 0 <= min_updates_per_step <= max_updates_per_step:
        raise ValueError(f"need 0 <= min ({min_updates_per_step}) <= max ({max_updates_per_step})")
    if min(step_s, update_s, batch_s, student_step_s) < 0 or student_step_s > step_s:
        raise ValueError("costs must be >= 0 and the student's part of a step at most the step")
    sampler_cores = min(cores, num_samplers)
    sampler_cpu = total_steps * step_s
    min_updates = math.ceil(min_updates_per_step * total_steps)
    max_updates = math.floor(max_updates_per_step * total_steps)

    def wall(sampler_cpu_s: float, learner_cpu_s: float, learner_thread_s: float) -> float:
        return max((sampler_cpu_s + learner_cpu_s) / cores, learner_thread_s, sampler_cpu_s / sampler_cores)

    cpu_update = update_s + batch_s
    return Projection(
        total_steps=total_steps,
        cores=cores,
        num_samplers=num_samplers,
        budget_s=budget_s,
        sampler_cpu_s=sampler_cpu,
        min_updates=min_updates,
        max_updates=max_updates,
        cpu_wall_min_s=wall(sampler_cpu, min_updates * cpu_update, min_updates * cpu_update),
        cpu_wall_max_s=wall(sampler_cpu, max_updates * cpu_update, max_updates * cpu_update),
        gpu_wall_s=wall(sampler_cpu, max_updates * batch_s, max_updates * batch_s),
        gpu_student_wall_s=wall(
            total_steps * (step_s - student_step_s), max_updates * batch_s, max_updates * batch_s
        ),
        needed_steps_per_s=total_steps / budget_s,
    )


# -- report ----------------------------------------------------------------------------------------
def _median(values: Sequence[float]) -> float:
    return statistics.median(values)


def _runs(values: Sequence[float], fmt: str) -> str:
    return " / ".join(format(v, fmt) for v in values)


def _hours(seconds: float) -> str:
    return f"{seconds / 3600:.1f} h"


def format_table(
    samplers: Sequence[SamplerTiming],
    learners: Sequence[LearnerTiming],
    memory: BufferMemory,
    sampler_label: str = "1 sampler, 1 game, student acting, teacher labelling",
) -> list[str]:
    """The Markdown table: medians of the repeats (wall clock, every run listed, and CPU time)."""
    lines = [
        "| case | median (wall clock) | runs (wall clock) | median (process CPU time) |",
        "|---|---|---|---|",
    ]

    def row(case: str, value: Callable[[Any, bool], float], timings: Sequence[Any], fmt: str) -> None:
        wall = [value(t, False) for t in timings]
        cpu = _median([value(t, True) for t in timings])
        lines.append(f"| {case} | {format(_median(wall), fmt)} | {_runs(wall, fmt)} | {format(cpu, fmt)} |")

    row(
        f"sampler: env steps/s ({sampler_label})",
        SamplerTiming.steps_per_s,
        samplers,
        ",.1f",
    )
    row("sampler: ms per step, total", lambda t, cpu: 1e3 / t.steps_per_s(cpu), samplers, ".1f")
    labels = {
        "render": "render (`World.render`, TinyRenderer 120x120)",
        "env": "env step without render and opponents (physics, rays, reward, resets)",
        "opponents": "opponents' forward (target + 2 distractors, pool snapshots)",
        "student": "student forward (CNN + ConvLSTM + LSTM, one step)",
        "teacher": "teacher forward (meta tracker, grounded state)",
        "other": "rest (frame compression, action sampling, recording)",
    }
    for part in PARTS:
        row(
            f"sampler: ms per step, {labels[part]}",
            lambda t, cpu, part=part: t.ms_per_step(part, cpu),
            samplers,
            ".2f",
        )
    b, w = learners[0].batch_size, learners[0].window
    row(
        f"learner: sequence-steps/s, `update` ({b} x {w} per update)",
        LearnerTiming.seq_steps_per_s,
        learners,
        ".1f",
    )
    row("learner: s per update", LearnerTiming.s_per_update, learners, ".2f")
    row(
        "learner: ms per batch assembly (`EpisodeBuffer.sample`)", LearnerTiming.ms_per_batch, learners, ".1f"
    )
    row(
        "learner: sequence-steps/s with batch assembly",
        lambda t, cpu: t.seq_steps_per_s(cpu, with_batching=True),
        learners,
        ".1f",
    )
    m = memory
    h, wd, c = m.frame_shape
    per_episode = m.bytes_per_frame_episodes
    buffer = f"buffer: {m.episodes} x {m.steps_per_episode} steps"
    lines += [
        f"| buffer: compressed bytes per {h}x{wd} frame ({m.real_frames} real frames of {m.real_episodes} "
        f"augmented episodes; per episode {min(per_episode):,.0f}..{max(per_episode):,.0f}) "
        f"| {m.bytes_per_frame:,.0f} (x{m.compression:.1f} smaller than {h * wd * c:,}) | measured once | |",
        f"| {buffer}, `memory_bytes()` | {m.memory_bytes / GIB:.2f} GiB (frames {m.frame_bytes / GIB:.2f}) "
        "| measured once | |",
        f"| {buffer}, process RSS growth | {m.rss_growth / GIB:.2f} GiB | measured once | |",
        f"| {buffer}, raw uint8 frames | {m.raw_bytes / GIB:.2f} GiB ({m.raw_bytes / 1e9:.1f} GB) | arithmetic | |",
    ]
    return lines


def project_measured(
    config: DistillConfig,
    samplers: Sequence[SamplerTiming],
    learners: Sequence[LearnerTiming],
    cores: int,
    cpu: bool,
) -> tuple[Projection, float, float, float]:
    """:func:`project` of ``config``'s budget from the medians (wall clock or CPU time); also returns
    the per-step, per-update and per-batch costs it used."""
    lr = config.learner
    step_s = 1.0 / _median([t.steps_per_s(cpu) for t in samplers])
    student_s = _median([t.ms_per_step("student", cpu) for t in samplers]) / 1e3
    # For the config's batch, whatever --batch-size measured (the cost scales with the windows).
    scale = lr.batch_size / learners[0].batch_size
    update_s = scale * _median([t.s_per_update(cpu) for t in learners])
    batch_s = scale * _median([t.ms_per_batch(cpu) for t in learners]) / 1e3
    projection = project(
        config.total_steps,
        lr.min_updates_per_step,
        lr.max_updates_per_step,
        step_s,
        update_s,
        batch_s,
        min(student_s, step_s),
        cores,
        config.sampler.num_samplers,
    )
    return projection, step_s, update_s, batch_s


def format_projection(
    p: Projection, step_s: float, update_s: float, batch_s: float, source: str
) -> list[str]:
    """The projection, in words; ``source`` says where the costs come from."""
    ups = p.min_updates / p.total_steps, p.max_updates / p.total_steps
    sampler_cores = min(p.cores, p.num_samplers)
    return [
        f"Projection of the paper budget from {source}: {1e3 * step_s:.1f} ms per sampler step, "
        f"{update_s:.2f} s per update, {1e3 * batch_s:.1f} ms per batch assembly ({p.total_steps:,} "
        f"sampler steps, {p.num_samplers} samplers, ratio bounds {ups[0]:g}..{ups[1]:g} updates per step, "
        f"i.e. {p.min_updates:,}..{p.max_updates:,} updates; lower bounds: single-threaded processes "
        f"packed perfectly on {p.cores} cores):",
        f"- sampling alone: {_hours(p.sampler_cpu_s)} of CPU, {_hours(p.sampler_cpu_s / sampler_cores)} "
        f"of wall on {sampler_cores} cores;",
        f"- CPU learner: at least {_hours(p.cpu_wall_min_s)} (the fewest updates the ratio allows), "
        f"{_hours(p.cpu_wall_max_s)} at the most;",
        f"- GPU learner (the update moves off the CPU, the learner then sits at the maximum ratio; "
        f"the samplers still render and run the student on the CPU): at least {_hours(p.gpu_wall_s)};",
        f"- GPU learner and the samplers' student forward on the GPU too (sampler.device=cuda; "
        f"render, env, opponents and compression stay on the CPU): at least {_hours(p.gpu_student_wall_s)};",
        f"- the {_hours(p.budget_s)} target needs {p.needed_steps_per_s:.0f} sampler steps/s in aggregate, "
        f"{1e3 * p.cores / p.needed_steps_per_s:.1f} CPU-ms per step on {p.cores} cores.",
    ]


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--steps", type=int, default=300, help="measured sampler steps per repeat")
    parser.add_argument("--warmup", type=int, default=30, help="sampler steps before measuring")
    parser.add_argument("--updates", type=int, default=3, help="measured learner updates per repeat")
    parser.add_argument("--batch-size", type=int, default=None, help="windows per batch (default: config)")
    parser.add_argument("--repeats", type=int, default=3, help="repeats; the median is reported")
    parser.add_argument("--fill-episodes", type=int, default=6, help="real episodes for learner and memory")
    parser.add_argument("--fill-episode-steps", type=int, default=100, help="their length limit")
    parser.add_argument("--buffer-episodes", type=int, default=None, help="default: config (500)")
    parser.add_argument("--buffer-steps", type=int, default=500, help="steps per synthetic buffer episode")
    parser.add_argument("--cores", type=int, default=2, help="cores of the projection")
    add_config_arguments(
        parser,
        default_preset="paper",
        resume=False,
        progress=False,
        example="sampler.beta.hold=0",
        print_config=False,
    )  # as distill's
    parser.add_argument("--zoo", default=None, help="pool (default: the preset's, zoo/meta)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--threads", type=int, default=1, help="torch intra-op threads")
    parser.add_argument("--quick", action="store_true", help="a tiny run for a smoke test")
    args = parser.parse_args(argv)
    print(f"machine: {describe_cpu()}")  # figures compare only on the same processor
    if args.quick:
        args.steps, args.warmup, args.updates, args.repeats = 10, 3, 1, 1
        args.fill_episodes, args.fill_episode_steps = 2, 25
        args.buffer_episodes, args.buffer_steps = 10, 100
        args.batch_size = args.batch_size or 2
    configure_torch(args.threads)
    config = DistillConfig.from_preset(
        args.preset, ([f"zoo={args.zoo}"] if args.zoo else []) + args.overrides
    )
    lr = config.learner
    batch_size = args.batch_size or lr.batch_size
    zoo = Zoo.open(config.zoo)
    teacher = teacher_entry(zoo, config.teacher_step)

    samplers = bench_sampler(config, zoo, teacher, args.steps, args.warmup, args.repeats, args.seed)
    real = collect_episodes(config, zoo, teacher, args.fill_episodes, args.fill_episode_steps, args.seed + 1)
    small = EpisodeBuffer(lr.buffer_episodes, lr.window)
    for episode in real:
        small.add(episode)
    learners = bench_learner(config, small, batch_size, args.updates, args.repeats, args.seed)
    memory = bench_buffer_memory(
        real, args.buffer_episodes or lr.buffer_episodes, args.buffer_steps, lr.window
    )

    print(
        f"preset={args.preset} overrides={args.overrides} games={config.sampler.games_per_sampler} "
        f"beta={config.beta_schedule()(0)} zoo={config.zoo} teacher=step {teacher.step} image={config.game.image_size} "
        f"augment={config.game.augment} distractors={config.game.num_distractors} steps={args.steps} "
        f"warmup={args.warmup} updates={args.updates} batch={batch_size}x{lr.window} repeats={args.repeats} "
        f"threads={th.get_num_threads()} real episodes={len(real)} (<= {args.fill_episode_steps} steps) "
        f"buffer build {memory.build_s:.1f} s"
    )
    games, beta = config.sampler.games_per_sampler, config.beta_schedule()(0)
    acting = "teacher driving, no student forward pass" if beta >= 1 else f"student acting (beta {beta:g})"
    label = f"1 sampler, {games} game{'s' if games > 1 else ''}, {acting}, teacher labelling"
    print("\n".join(format_table(samplers, learners, memory, label)))
    sources = {
        False: "the wall-clock costs (as measured on this machine, loaded: each piece includes its waits for a core)",
        True: "the process CPU-time costs (what the pieces cost on free cores)",
    }
    for cpu, source in sources.items():
        print()
        print(
            "\n".join(
                format_projection(*project_measured(config, samplers, learners, args.cores, cpu), source)
            )
        )


if __name__ == "__main__":
    main()
