"""``python -m sb3_avt.compare``: two results files' rows side by side with the difference's SE."""

from __future__ import annotations

import json
import math

import pytest

from sb3_avt.compare import main as compare
from sb3_avt.measure.results import TableFile
from sb3_avt.reporting.difference import differences
from sb3_avt.reporting.results_readme import read_measured


def _table(path, rows):
    TableFile.of({"tracker": "t.zip", "episodes": 100, "seed": 7_000_000, "rows": rows}).write(path)
    return path


def _row(ar, ar_se, sr, sr_se):
    return {"AR": ar, "AR_se": ar_se, "SR": sr, "SR_se": sr_se, "EL": 500.0, "lost": 1 - sr, "episodes": 100}


def test_difference_and_its_standard_error(tmp_path, capsys):
    a = _table(
        tmp_path / "a.json", {"Nav-0": _row(391.0, 4.0, 1.0, 0.0), "Nav-4": _row(303.0, 6.0, 0.90, 0.03)}
    )
    b = _table(
        tmp_path / "b.json", {"Nav-4": _row(253.0, 8.0, 0.91, 0.04), "Meta-2": _row(1.0, 1.0, 1.0, 0.0)}
    )
    found = differences(read_measured(a), read_measured(b), ["AR", "SR", "lost"])
    assert [(d.setting, d.metric) for d in found] == [("nav-4", "AR"), ("nav-4", "SR"), ("nav-4", "lost")]
    ar, sr, lost = found
    assert ar.diff == 50.0 and ar.se == pytest.approx(10.0) and ar.z == pytest.approx(5.0)
    assert sr.diff == pytest.approx(-0.01) and sr.se == pytest.approx(math.hypot(0.03, 0.04))
    assert lost.se is None and lost.z is None  # no standard error in the file: none invented
    out = tmp_path / "table.md"
    text = compare([str(a), str(b), "--labels", "new", "old", "--out", str(out)])
    assert (
        "| simple_room | nav-4 | 303.0 | 253.0 | +50.0 (10.0) | +5.0 | 0.90 | 0.91 | -0.01 (0.05) | -0.2 |"
        in text
    )
    assert out.read_text() == text + "\n" and text in capsys.readouterr().out


@pytest.mark.parametrize(
    "case, why",
    [
        ("missing", "B {b}: no such file"),
        ("curriculum", "has no evaluation rows"),
        ("disjoint", "no scene and setting in both files"),
        ("metric", "invalid choice: 'XR'"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, case, why):
    a = _table(tmp_path / "a.json", {"Nav-0": _row(1.0, 1.0, 1.0, 0.0)})
    b = tmp_path / "b.json"
    args = [str(a), str(b)]
    if case == "curriculum":
        b.write_text(
            json.dumps(
                {
                    "episodes": 2,
                    "seed": 0,
                    "command": "x",
                    "rows": [{"tracker": "f", "step": 0, "AR": 1, "SR": 1}],
                }
            )
        )
    elif case == "disjoint":
        _table(b, {"Nav-4": _row(1.0, 1.0, 1.0, 0.0)})
    elif case == "metric":
        _table(b, {"Nav-0": _row(1.0, 1.0, 1.0, 0.0)})
        args += ["--metrics", "XR"]
    with pytest.raises(SystemExit) as exit_:
        compare(args)
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert exit_.value.code == 2 and why.format(b=b) in err
