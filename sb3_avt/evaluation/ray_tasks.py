"""A tracker's table columns as Ray tasks (``evaluate_tracker --backend ray``), one task a column
(the adversarial test's seeds: :mod:`sb3_avt.adversarial.ray_tasks`).

Each ``(scene, setting)`` column is an independent job (``num_cpus=1``): the task opens the pool
at its path (a path every node must see, as for the DAgger samplers), loads the tracker from its
parameters (never unpickled), draws Meta-x teams from the opponents' pool, and plays the
column's episodes with the same seeds as a local run, so a column's rows are the same either way.
The driver gathers the columns with ``ray.wait`` as they finish and writes every results file
itself, so the files are never written by two processes at once.

``ray`` is optional (``pip install 'sb3_avt[ray]'``); ``address`` (or Ray's ``RAY_ADDRESS``) joins
a running cluster, else a local instance is started and shut down when the jobs are done.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

from sb3_avt.common.ray_setup import import_ray, start_ray
from sb3_avt.evaluation.columns import Measured, measure_column


def _column_task(
    zoo: str, step: int, deterministic: bool, opponents: str | None, column: tuple[str, str], options: dict
) -> Measured:
    from sb3_avt.common.actors import SB3Actor
    from sb3_avt.common.torch_setup import configure_torch
    from sb3_avt.pool.zoo import Zoo

    configure_torch(1)
    pool = Zoo.open(zoo)
    policy = pool.load_policy(pool.get("tracker", step))
    teams = Zoo.open(opponents) if opponents is not None else pool
    rows, seconds = measure_column(SB3Actor(policy, deterministic=deterministic), teams, column, **options)
    return column, rows, seconds


class RayColumnTasks:
    """Columns of the pool tracker at ``step`` in ``zoo`` as Ray tasks.

    Args:
        zoo: the pool holding the tracker (a path every node sees).
        step: the tracker's pool step.
        deterministic: take the most likely action instead of sampling.
        opponents: the pool Meta-x teams are drawn from (``None``: ``zoo``).
        address: the Ray cluster to join (``None``: ``RAY_ADDRESS``, else a local instance).
    """

    def __init__(
        self,
        zoo: str | Path,
        step: int,
        deterministic: bool = False,
        opponents: str | Path | None = None,
        address: str | None = None,
    ) -> None:
        self.ray = import_ray("--backend ray")
        self.zoo = Path(zoo).resolve().as_posix()
        self.step = int(step)
        self.deterministic = deterministic
        self.opponents = None if opponents is None else Path(opponents).resolve().as_posix()
        self.address = address

    def run(self, columns: Sequence[tuple[str, str]], options: Mapping[str, Any]) -> Iterator[Measured]:
        """Submit every column at once; yield each as it finishes. A failed task raises here."""
        if not columns:
            return
        ray = self.ray
        started = start_ray(ray, self.address)
        try:
            task = ray.remote(num_cpus=1, max_retries=1)(_column_task)
            pending = [
                task.remote(self.zoo, self.step, self.deterministic, self.opponents, tuple(c), dict(options))
                for c in columns
            ]
            while pending:
                ready, pending = ray.wait(pending, num_returns=1)
                yield ray.get(ready[0])
        finally:
            if started:
                ray.shutdown()


__all__ = ["RayColumnTasks"]
