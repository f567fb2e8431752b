"""Sampler processes: each builds its own games, loads teacher and pool from paths, and sends episodes back.

Processes are started with the ``"spawn"`` context by default (``"forkserver"`` works too; plain
``fork`` is avoided because the learner holds torch threads and, on a GPU, a CUDA context). Each
receives the config and the teacher's pool step, never live objects, and talks to the learner over:

- its own *parameter queue* (size 1): the learner publishes the student's ``state_dict`` as CPU
  numpy arrays with the collected-steps count that the beta schedule reads. A publication finding
  the queue still full is skipped, so a sampler acts with parameters at most two publications old;
  the sampler reads its queue before every step and keeps the newest message;
- the shared *episode queue* (``queue_size`` episodes): finished :class:`Episode` objects (compressed
  frames, so about 0.5 MB per 100 steps). When the learner stops taking episodes (it is behind
  its minimum update ratio) the queue fills and the samplers block on ``put``;
- a *stop event*, checked at every blocking call, so :meth:`SamplerProcesses.close` ends them
  cleanly; processes that do not end in time are terminated (by handle, only these processes).

A sampler that fails sends its traceback through the episode queue; the learner raises it. A
sampler whose learner died without setting the stop event (killed by a signal) notices at its next
step and exits, instead of running on as an orphan.
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import queue
import traceback
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch as th

from sb3_avt.common.torch_setup import configure_torch
from sb3_avt.distill.buffer import Episode
from sb3_avt.distill.config import DistillConfig
from sb3_avt.distill.models import load_numpy_state_dict, make_student_policy, teacher_entry
from sb3_avt.distill.sampler import make_sampler
from sb3_avt.pool.zoo import Zoo

_POLL_S = 0.5


class SamplerError(RuntimeError):
    """A sampler process failed (its traceback is in the message) or died."""


@dataclass(frozen=True)
class SamplerSpec:
    """What a sampler process needs to build itself (picklable by value)."""

    config: DistillConfig
    teacher_step: int
    sampler_id: int
    seed: int


def _orphaned() -> bool:
    """True in a sampler process whose learner (its parent) is gone."""
    parent = mp.parent_process()
    return parent is not None and not parent.is_alive()


def _put(q: Any, item: Any, stop: Any) -> bool:
    """Blocking put that gives up when ``stop`` is set or the learner is gone; True if the item went in."""
    while not stop.is_set() and not _orphaned():
        try:
            q.put(item, timeout=_POLL_S)
            return True
        except queue.Full:
            continue
    return False


def _latest(q: Any) -> Any:
    """The newest message of ``q``, or None (never blocks)."""
    message = None
    while True:
        try:
            message = q.get_nowait()
        except queue.Empty:
            return message


def build_sampler(spec: SamplerSpec) -> tuple[Any, Any]:
    """The student (untrained, eval mode) and the sampler of ``spec``, built from paths and plain
    data; used by the sampler processes and the Ray actors alike."""
    config = spec.config
    configure_torch(config.sampler.threads)
    th.manual_seed(spec.seed)
    device = th.device(config.sampler.device)
    zoo = Zoo.open(config.zoo)
    student = make_student_policy(config, device)
    student.set_training_mode(False)
    entry = teacher_entry(zoo, spec.teacher_step)
    return student, make_sampler(config, zoo, entry, student, spec.seed, spec.sampler_id, device)


def sampler_main(spec: SamplerSpec, episodes: Any, params: Any, stop: Any) -> None:
    """Entry point of a sampler process (see the module docstring)."""
    sampler = None
    try:
        student, sampler = build_sampler(spec)
        message = None
        while message is None and not stop.is_set():
            try:
                message = params.get(timeout=_POLL_S)
            except queue.Empty:
                continue
        if message is None:
            return
        load_numpy_state_dict(student, message[1])
        sampler.beta_step = int(message[0])
        while not stop.is_set():
            if _orphaned():
                return  # the learner was killed (no stop event came): do not run on as an orphan
            message = _latest(params)
            if message is not None:
                sampler.beta_step = int(message[0])
                load_numpy_state_dict(student, message[1])
            for episode in sampler.step():
                if not _put(episodes, ("episode", spec.sampler_id, episode), stop):
                    return
    except BaseException:
        _put(episodes, ("error", spec.sampler_id, traceback.format_exc()), stop)
    finally:
        if stop.is_set() or _orphaned():
            # shutting down, or the learner is gone: exit even if nobody reads the queue any more
            # (else the process waits forever for its queue's feeder thread to flush into the pipe)
            episodes.cancel_join_thread()
        if sampler is not None:
            sampler.close()


class SamplerProcesses:
    """``config.sampler.num_samplers`` sampler processes feeding one episode queue.

    Args:
        config: the stage's config.
        teacher_step: the teacher's pool step (resolved by the learner, so every process agrees).
        params: the student's first parameters (numpy ``state_dict``).
        beta_step: the collected-steps count the beta schedule starts from.
        seed: base seed; sampler ``i`` uses ``seed + 1000 * (i + 1)``.
        start_method: ``"spawn"`` or ``"forkserver"``.
    """

    def __init__(
        self,
        config: DistillConfig,
        teacher_step: int,
        params: dict[str, np.ndarray],
        beta_step: int = 0,
        seed: int = 0,
        start_method: str = "spawn",
    ) -> None:
        if start_method not in ("spawn", "forkserver"):
            raise ValueError(f"start_method={start_method!r} invalid; valid: 'spawn', 'forkserver'")
        n = config.sampler.num_samplers
        if n < 1:
            raise ValueError("SamplerProcesses needs sampler.num_samplers >= 1 (0 samples in-process)")
        ctx = mp.get_context(start_method)
        self.episodes = ctx.Queue(maxsize=config.sampler.queue_size)
        self.params = [ctx.Queue(maxsize=1) for _ in range(n)]
        self.stop = ctx.Event()
        self.published = 0
        self.processes = []
        self.publish(params, beta_step)
        for i in range(n):
            spec = SamplerSpec(config, teacher_step, i, seed + 1000 * (i + 1))
            process = ctx.Process(
                target=sampler_main,
                args=(spec, self.episodes, self.params[i], self.stop),
                name=f"dagger-sampler-{i}",
                daemon=True,
            )
            process.start()
            self.processes.append(process)

    def publish(self, params: dict[str, np.ndarray], beta_step: int) -> int:
        """Offer new student parameters to every sampler; returns how many queues took them."""
        taken = 0
        for q in self.params:
            try:
                q.put_nowait((int(beta_step), params))
                taken += 1
            except queue.Full:
                pass
        self.published += 1
        return taken

    def _unpack(self, message: tuple[str, int, Any]) -> Episode:
        kind, sampler_id, payload = message
        if kind == "error":
            raise SamplerError(f"sampler {sampler_id} failed:\n{payload}")
        return payload

    def get(self, timeout: float) -> list[Episode]:
        """The next episode (a list of one), or ``[]`` after ``timeout`` s (checking that the samplers live)."""
        try:
            return [self._unpack(self.episodes.get(timeout=timeout))]
        except queue.Empty:
            self.check_alive()
            return []

    def get_nowait(self) -> list[Episode]:
        """Every episode waiting in the queue now."""
        out = []
        while True:
            try:
                out.append(self._unpack(self.episodes.get_nowait()))
            except queue.Empty:
                return out

    def check_alive(self) -> None:
        dead = [p.name for p in self.processes if not p.is_alive()]
        if dead and not self.stop.is_set():
            # a failing sampler reports before exiting: read what it sent
            self.get_nowait()
            raise SamplerError(f"sampler processes {dead} exited without reporting an error")

    def close(self, timeout: float = 10.0) -> None:
        """Stop the samplers, draining the queue while they exit; terminate any that do not."""
        self.stop.set()
        for p in self.processes:
            p.join(timeout=0.1)
        for p in self.processes:
            for _ in range(int(timeout / 0.1)):
                if not p.is_alive():
                    break
                with contextlib.suppress(queue.Empty):
                    self.episodes.get_nowait()
                p.join(timeout=0.1)
            if p.is_alive():
                p.terminate()
                p.join(timeout=1.0)
        for q in (self.episodes, *self.params):
            q.cancel_join_thread()
            q.close()
