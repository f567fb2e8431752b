"""Two results files side by side: each metric of A and B and their difference with its standard error.

A's and B's episodes are independent samples (other trackers, or other seeds), so the standard
error of ``A - B`` is ``sqrt(se_A**2 + se_B**2)``; ``z`` is the difference in those units (about 2 or
more: unlikely to be noise). A metric without a standard error in a file (e.g. ``Freq``) is shown as
it is, and its difference without one. ``collisions``: steps an episode in contact with anything.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from sb3_avt.reporting.comparison import Measured
from sb3_avt.reporting.tables import markdown_table

#: Metrics a comparison may show; the first two are the default.
METRICS = ("AR", "SR", "EL", "mislead", "lost", "Freq", "collisions")
_FORMATS = {"AR": "{:.1f}", "EL": "{:.0f}", "collisions": "{:.1f}"}

__all__ = ["METRICS", "Difference", "difference_markdown", "differences"]


@dataclass(frozen=True)
class Difference:
    """One metric of one scene and setting in both files."""

    scene: str
    setting: str
    metric: str
    a: float
    b: float
    a_se: float | None
    b_se: float | None

    @property
    def diff(self) -> float:
        return self.a - self.b

    @property
    def se(self) -> float | None:
        """The difference's standard error, if both sides have one."""
        if self.a_se is None or self.b_se is None:
            return None
        return math.sqrt(self.a_se**2 + self.b_se**2)

    @property
    def z(self) -> float | None:
        se = self.se
        return None if not se else self.diff / se


def _by_key(rows: Sequence[Measured]) -> dict[tuple[str, str], Mapping[str, Any]]:
    return {(m.scene, m.setting): m.summary for m in rows}


def differences(
    a: Sequence[Measured], b: Sequence[Measured], metrics: Sequence[str] = ("AR", "SR")
) -> list[Difference]:
    """Every metric of every scene and setting both ``a`` and ``b`` hold, in ``a``'s order.

    Raises:
        ValueError: an unknown metric, or no scene and setting in common.
    """
    bad = [m for m in metrics if m not in METRICS]
    if bad or not metrics:
        raise ValueError(f"metrics {list(metrics)} invalid; valid: some of {list(METRICS)}")
    rows_a, rows_b = _by_key(a), _by_key(b)
    common = [k for k in rows_a if k in rows_b]
    if not common:
        raise ValueError(f"no scene and setting in both files: {sorted(rows_a)} against {sorted(rows_b)}")
    out = []
    for key in common:
        sa, sb = rows_a[key], rows_b[key]
        for metric in metrics:
            if sa.get(metric) is None or sb.get(metric) is None:
                continue
            out.append(
                Difference(
                    *key,
                    metric,
                    float(sa[metric]),
                    float(sb[metric]),
                    sa.get(f"{metric}_se"),
                    sb.get(f"{metric}_se"),
                )
            )
    return out


def _fmt(metric: str, value: float | None) -> str:
    return "-" if value is None else _FORMATS.get(metric, "{:.2f}").format(value)


def difference_markdown(found: Sequence[Difference], label_a: str = "A", label_b: str = "B") -> str:
    """A table: one line per scene and setting, for each metric A, B, ``A - B (SE)`` and ``z``."""
    metrics = list(dict.fromkeys(d.metric for d in found))
    header = ["scene", "setting"]
    for m in metrics:
        header += [f"{m} {label_a}", f"{m} {label_b}", f"{m} {label_a} - {label_b} (SE)", f"{m} z"]
    lines: dict[tuple[str, str], dict[str, Difference]] = {}
    for d in found:
        lines.setdefault((d.scene, d.setting), {})[d.metric] = d
    rows = []
    for (scene, setting), by_metric in lines.items():
        cells = [scene, setting]
        for m in metrics:
            d = by_metric.get(m)
            if d is None:
                cells += ["-"] * 4
                continue
            diff = ("+" if d.diff > 0 else "") + _fmt(m, d.diff)
            cells += [
                _fmt(m, d.a),
                _fmt(m, d.b),
                diff + (f" ({_fmt(m, d.se)})" if d.se is not None else ""),
                "-" if d.z is None else f"{d.z:+.1f}",
            ]
        rows.append(cells)
    return markdown_table(header, rows)
