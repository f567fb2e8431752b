"""The adversarial test's report: ``README.md`` and ``adversarial.png`` from a results payload.

The payload is what :func:`sb3_avt.adversarial.runs.run_trackers` writes to ``adversarial.json``.
:func:`plot_adversarial` draws one mean line and a shaded SEM band per tracker.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from sb3_avt.adversarial.curves import CurveSummary  # noqa: E402
from sb3_avt.adversarial.runs import PLOT, REPORT  # noqa: E402
from sb3_avt.common.config_io import write_atomic  # noqa: E402
from sb3_avt.reporting.tables import markdown_table, value_se  # noqa: E402

__all__ = ["plot_adversarial", "write_report"]


def plot_adversarial(summaries: Mapping[str, CurveSummary], title: str = "Adversarial testing") -> plt.Figure:
    """The tracker's episode return against the adversaries' interactions: a mean line and a shaded
    SEM band per tracker (``summaries`` maps a tracker's name to its :class:`CurveSummary`)."""
    if not summaries:
        raise ValueError("plot_adversarial() needs at least one tracker's summary")
    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    for name, s in summaries.items():
        x = s.grid / 1e3
        (line,) = ax.plot(x, s.mean, marker="o", markersize=3, label=f"{name} ({int(s.n.max())} seeds)")
        sem = np.nan_to_num(s.sem)
        ax.fill_between(x, s.mean - sem, s.mean + sem, color=line.get_color(), alpha=0.25, linewidth=0)
    ax.set_xlabel("adversaries' learning interactions (K)")
    ax.set_ylabel("tracker's episode return")
    ax.grid(alpha=0.3)
    ax.legend()
    ax.set_title(title)
    fig.tight_layout()
    return fig


def _fmt(mean: float | None, sem: float | None = None, digits: int = 1, n: int | None = None) -> str:
    return value_se(mean, f"{{:.{digits}f}}", sem)


def _mean(values: np.ndarray) -> float | None:
    return float(np.mean(values)) if len(values) else None


def write_report(out: Path, payload: dict[str, Any]) -> str:
    """``README.md`` and the plot from the results ``payload``; returns the Markdown."""
    config = payload["config"]
    summaries = {
        name: CurveSummary.from_dict(t["summary"]) for name, t in payload["trackers"].items() if t["curves"]
    }
    if summaries:
        title = f"Adversarial testing (target + {config['num_distractors']} distractors)"
        plot_adversarial(summaries, title=title).savefig(out / PLOT, dpi=110)
    lines = [
        "# Adversarial testing",
        "",
        f"`{payload['command']}` (git `{payload['git_revision']}`). The tracker is frozen; the target and "
        f"{config['num_distractors']} distractors start from the pool `{payload['zoo']}`'s latest meta "
        f"policies and learn for {config['interactions']:,} interactions in alternating "
        f"{config['phase_interactions']:,}-interaction phases ({' / '.join(config['order'])}), "
        f"seeds {config['seeds']}. Each point of the curve: {config['eval_episodes']} episodes per seed against "
        f"the adversaries as they are then (learning paused), before learning and every "
        f"{config['eval_every']:,} interactions; start: before learning, final: after "
        f"{config['interactions']:,}. Rewards are the tracker's episode returns, mean ± SEM over seeds "
        "(drop: start - final, paired by seed); SR pooled over seeds' episodes; interactions/s: learning "
        "interactions per second of learning (evaluations excluded).",
        "",
        f"![reward curve]({PLOT})",
        "",
    ]
    header = [
        "tracker",
        "start reward",
        "final reward",
        "drop",
        "start SR",
        "final SR",
        "seeds",
        "interactions/s",
    ]
    rows = [
        [
            name,
            _fmt(**t["table"]["start"]),
            _fmt(**t["table"]["final"]),
            _fmt(**t["table"]["drop"]),
            _fmt(t["success"]["start"], digits=2),
            _fmt(t["success"]["final"], digits=2),
            str(len(t["curves"])),
            _fmt(t["interactions_per_s"], digits=0),
        ]
        for name, t in payload["trackers"].items()
        if t["curves"]
    ]
    lines += [
        markdown_table(header, rows),
        "",
        "Per seed (mean return of the seed's evaluation episodes):",
        "",
    ]
    per_seed = []
    for name, t in payload["trackers"].items():
        for c in t["curves"]:
            x, y, ok = (np.asarray(c[k]) for k in ("interactions", "returns", "success"))
            first, last = x == 0, x == config["interactions"]
            per_seed.append(
                [
                    name,
                    str(c["seed"]),
                    _fmt(_mean(y[first])),
                    _fmt(_mean(y[last])),
                    _fmt(_mean(ok[first]), digits=2),
                    _fmt(_mean(ok[last]), digits=2),
                ]
            )
    header = ["tracker", "seed", "start reward", "final reward", "start SR", "final SR"]
    lines.append(markdown_table(header, per_seed))
    lines += [
        "",
        "Trackers: " + "; ".join(f"{n}: `{t['description']}`" for n, t in payload["trackers"].items()),
    ]
    if payload.get("combined_from"):
        lines += ["", "Combined from the runs (same config and pool):", ""]
        lines += [
            f"- `{r['folder']}`: `{r['command']}` (git `{r['git_revision']}`)"
            for r in payload["combined_from"]
        ]
    text = "\n".join(lines) + "\n"
    write_atomic(out / REPORT, text)
    return text
