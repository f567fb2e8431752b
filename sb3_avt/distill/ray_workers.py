"""DAgger samplers as Ray actors (``sampler.backend: ray``): the same samplers, on any node of a cluster.

:class:`RaySamplers` has the interface of :class:`~sb3_avt.distill.workers.SamplerProcesses`
(``publish``, ``get``, ``get_nowait``, ``close``), so the learner's loop is unchanged:

- every sampler is an actor (``num_cpus=1``; ``num_gpus=1`` when ``sampler.device`` is ``"cuda"``)
  that builds its games, teacher and pool from the config, as a sampler process does. The pool is
  read from ``config.zoo``, a path every node must see (a shared file system);
- each actor has one ``collect`` call in flight; the learner takes finished episodes with
  ``ray.wait`` and only then asks that actor for the next, so a learner behind its minimum ratio
  holds the samplers back as the bounded queue does;
- parameters are put into the object store once per publication (``ray.put``) and every actor
  is told to load them; an actor that has not loaded the previous publication yet is skipped, so
  it acts with parameters at most two publications old, as with processes;
- an actor that dies is restarted by Ray (``max_restarts``) and rebuilds itself; its lost episode
  is simply not collected and the learner's progress is kept. An error raised inside a sampler is
  raised by the learner as :class:`~sb3_avt.distill.workers.SamplerError`.

Arrays that come out of the object store are read-only; episodes are copied on arrival (the
learner's state refresh writes into them). ``ray`` is an optional dependency: ``pip install
.[ray]``. ``sampler.ray_address`` (or Ray's own ``RAY_ADDRESS``) joins a running cluster; without
either, a local Ray instance is started and shut down with the samplers.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from sb3_avt.common.ray_setup import import_ray as _import_ray
from sb3_avt.common.ray_setup import start_ray
from sb3_avt.distill.buffer import Episode
from sb3_avt.distill.config import DistillConfig
from sb3_avt.distill.workers import SamplerError, SamplerSpec, build_sampler


def import_ray() -> Any:
    """The ``ray`` module, or ``ImportError`` saying how to install it."""
    return _import_ray("sampler.backend=ray")


class SamplerActor:
    """One sampler inside a Ray actor (the class is wrapped by ``ray.remote`` in :class:`RaySamplers`)."""

    def __init__(self, spec: SamplerSpec) -> None:
        self.student, self.sampler = build_sampler(spec)

    def load(self, message: tuple[int, dict[str, np.ndarray]]) -> int:
        """Take the student's parameters and the beta step; returns the step."""
        from sb3_avt.distill.models import load_numpy_state_dict

        beta_step, params = message
        load_numpy_state_dict(self.student, params)
        self.sampler.beta_step = int(beta_step)
        return int(beta_step)

    def collect(self) -> list[Episode]:
        """Step the games until at least one episode ends; returns the finished episodes."""
        import torch as th

        with th.no_grad():
            return self.sampler.collect(min_episodes=1)

    def pid(self) -> int:
        import os

        return os.getpid()

    def close(self) -> None:
        self.sampler.close()


def _writable(episode: Episode) -> Episode:
    """A copy of ``episode`` whose arrays are writable (object-store arrays are read-only)."""
    arrays = {
        f.name: np.array(getattr(episode, f.name))
        for f in dataclasses.fields(episode)
        if f.init and isinstance(getattr(episode, f.name), np.ndarray)
    }
    return dataclasses.replace(episode, frames=list(episode.frames), info=dict(episode.info), **arrays)


class RaySamplers:
    """``config.sampler.num_samplers`` sampler actors on a Ray cluster (local by default).

    Args:
        config: the stage's config (``sampler.backend == "ray"``).
        teacher_step: the teacher's pool step (resolved by the learner).
        params: the student's first parameters (numpy ``state_dict``).
        beta_step: the collected-steps count the beta schedule starts from.
        seed: base seed; sampler ``i`` uses ``seed + 1000 * (i + 1)`` (as the processes do).
        max_restarts: how often Ray restarts a dead sampler actor.
    """

    def __init__(
        self,
        config: DistillConfig,
        teacher_step: int,
        params: dict[str, np.ndarray],
        beta_step: int = 0,
        seed: int = 0,
        max_restarts: int = 3,
    ) -> None:
        ray = import_ray()
        n = config.sampler.num_samplers
        if n < 1:
            raise ValueError("RaySamplers needs sampler.num_samplers >= 1")
        self.ray = ray
        self.started_ray = start_ray(ray, config.sampler.ray_address)
        gpus = 1 if config.sampler.device == "cuda" else 0
        remote = ray.remote(num_cpus=1, num_gpus=gpus, max_restarts=max_restarts)(SamplerActor)
        self.actors = [
            remote.remote(SamplerSpec(config, teacher_step, i, seed + 1000 * (i + 1))) for i in range(n)
        ]
        self.published = 0
        #: ``collect`` calls lost to a dead or restarting actor (Ray restarts the actor itself).
        self.lost = 0
        self._loading: list[Any] = [None] * n
        self._latest: Any = None  # the newest publication's object ref (a restarted actor reloads it)
        self.publish(params, beta_step)
        self._inflight: dict[Any, int] = {a.collect.remote(): i for i, a in enumerate(self.actors)}

    def publish(self, params: dict[str, np.ndarray], beta_step: int) -> int:
        """Put new parameters into the object store once and offer them to every actor; returns
        how many took them (an actor still loading the previous publication is skipped)."""
        self._latest = self.ray.put((int(beta_step), params))
        taken = 0
        for i, actor in enumerate(self.actors):
            pending = self._loading[i]
            if pending is not None and not self.ray.wait([pending], timeout=0)[0]:
                continue
            self._loading[i] = actor.load.remote(self._latest)
            taken += 1
        self.published += 1
        return taken

    def _take(self, refs: list[Any]) -> list[Episode]:
        ray = self.ray
        out: list[Episode] = []
        for ref in refs:
            i = self._inflight.pop(ref)
            try:
                episodes = ray.get(ref)
            except ray.exceptions.RayTaskError as e:  # raised inside the sampler: a real failure
                raise SamplerError(f"sampler {i} failed:\n{e}") from None
            except ray.exceptions.RayActorError:  # the actor died: Ray restarts it, the episode is lost
                episodes = []
                self.lost += 1
                self._loading[i] = self.actors[i].load.remote(self._latest)  # rebuilt with fresh weights
            out += [_writable(e) for e in episodes]
            self._inflight[self.actors[i].collect.remote()] = i
        return out

    def get(self, timeout: float) -> list[Episode]:
        """The episodes of the first actor to finish within ``timeout`` s (``[]`` if none did)."""
        ready, _ = self.ray.wait(list(self._inflight), num_returns=1, timeout=timeout)
        return self._take(ready)

    def get_nowait(self) -> list[Episode]:
        """Every episode already finished."""
        ready, _ = self.ray.wait(list(self._inflight), num_returns=len(self._inflight), timeout=0)
        return self._take(ready)

    def close(self) -> None:
        """Kill the actors and, if it was started here, shut the local Ray instance down."""
        for actor in self.actors:
            self.ray.kill(actor, no_restart=True)
        self.actors = []
        self._inflight.clear()
        if self.started_ray:
            self.ray.shutdown()
