"""The adversarial test's seeds as Ray tasks (``adversarial_test --backend ray``), one task a seed.

An adversarial seed (:class:`RaySeedTasks`) is one independent run too: the task resolves the
frozen tracker from its plain-data spec (:attr:`~sb3_avt.evaluation.trackers.ResolvedTracker.spec`:
a name, absolute paths and options, so no policy is pickled), opens the adversaries' pool at its
path and returns the seed's curve as plain data; every seed of every tracker is submitted at once.
A seed's curve is the same on either backend: the run is seeded by the seed alone, and a task
runs with the config's torch threads as a local run does.

``ray`` is optional (``pip install 'sb3_avt[ray]'``); ``address`` (or Ray's ``RAY_ADDRESS``) joins
a running cluster, else a local instance is started and shut down when the seeds are done.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from pathlib import Path

from sb3_avt.adversarial.config import AdversarialConfig
from sb3_avt.adversarial.curves import AdversarialCurve
from sb3_avt.common.ray_setup import import_ray, start_ray


def _seed_task(spec: dict, zoo: str, config: dict, seed: int) -> dict:
    from sb3_avt.adversarial.trainer import AdversarialTest
    from sb3_avt.common.config_io import build
    from sb3_avt.evaluation.trackers import resolve_tracker_spec
    from sb3_avt.pool.zoo import Zoo

    tracker = resolve_tracker_spec(spec)
    test = AdversarialTest(
        tracker.make(seed),
        Zoo.open(zoo),
        build(AdversarialConfig, config),
        seed,
        tracker.view,
    )
    try:
        return test.run().to_dict()
    finally:
        test.close()


class RaySeedTasks:
    """Adversarial-test seeds as Ray tasks (``num_cpus`` = the config's torch threads).

    Args:
        zoo: the pool the adversaries start from (a path every node sees).
        address: the Ray cluster to join (``None``: ``RAY_ADDRESS``, else a local instance).
    """

    def __init__(self, zoo: str | Path, address: str | None = None) -> None:
        self.ray = import_ray("--backend ray")
        self.zoo = Path(zoo).resolve().as_posix()
        self.address = address

    def run(
        self, trackers: Mapping[str, dict], config: AdversarialConfig
    ) -> Iterator[tuple[str, AdversarialCurve]]:
        """Submit every seed of every tracker (``{label: spec}``) at once; yield ``(label, curve)``
        as each finishes. A failed task raises here."""
        from sb3_avt.common.config_io import to_dict

        if not trackers:
            return
        ray = self.ray
        started = start_ray(ray, self.address)
        try:
            task = ray.remote(num_cpus=config.threads, max_retries=1)(_seed_task)
            data = to_dict(config)
            labels = {
                task.remote(dict(spec), self.zoo, data, seed): label
                for label, spec in trackers.items()
                for seed in config.seeds
            }
            pending = list(labels)
            while pending:
                ready, pending = ray.wait(pending, num_returns=1)
                yield labels[ready[0]], AdversarialCurve.from_dict(ray.get(ready[0]))
        finally:
            if started:
                ray.shutdown()


__all__ = ["RaySeedTasks"]
