"""The notebooks run with their defaults (the shipped pool ``zoo/meta``, the repository's ``results/``)
and on a hand-made results folder, in ``notebooks/`` as Jupyter runs them, and are stored without
outputs. Episodes and snapshots are cut to one and two (``SB3_AVT_EPISODES``, ``SB3_AVT_POINTS``).

    jupyter execute notebooks/curriculum.ipynb --output ../outputs/curriculum   # the set-up's runner
"""

from __future__ import annotations

from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

from sb3_avt.measure.metrics import EpisodeRecord, summarise
from sb3_avt.measure.results import save_results, write_json
from sb3_avt.measure.runner import EvaluationResult

REPO = Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((REPO / "notebooks").glob("*.ipynb"))
TIMEOUT_S = 300


@pytest.fixture(scope="module")
def results_dir(tmp_path_factory) -> Path:
    """A results folder with one hand-made results file (the student in Nav-2), a teacher table and a curriculum."""
    root = tmp_path_factory.mktemp("results")
    records = [EpisodeRecord(180.0 + k, 500, True, None, 0.6, 0, 2, k) for k in range(3)]
    result = EvaluationResult("nav-2", records, summarise(records), {"env_kwargs": {"scene": "simple_room"}})
    save_results([result], root / "student" / "nav.json", {"tracker": "student", "command": "by hand"})
    teacher = summarise([EpisodeRecord(360.0, 500, True, None, 0.6, 0, 2, 0)])
    write_json(
        root / "meta" / "meta_tracker.json", {"tracker": "tracker/tracker-1.zip", "rows": {"Nav-2": teacher}}
    )
    rows = [{"step": s, "tracker": "meta tracker", **teacher} for s in (0, 100)]
    write_json(root / "meta" / "curriculum.json", {"episodes": 1, "rows": rows})
    return root


def _run(name: str) -> nbformat.NotebookNode:
    nb = nbformat.read(REPO / "notebooks" / name, as_version=4)
    NotebookClient(
        nb,
        timeout=TIMEOUT_S,
        kernel_name="python3",
        resources={"metadata": {"path": str(REPO / "notebooks")}},
    ).execute()
    return nb


def _outputs(nb: nbformat.NotebookNode, mime: str) -> list[str]:
    return [
        str(out["data"][mime])
        for cell in nb.cells
        if cell.cell_type == "code"
        for out in cell.get("outputs", [])
        if mime in out.get("data", {})
    ]


@pytest.fixture
def notebook_env(monkeypatch, results_dir):
    """The notebooks' defaults but one episode a snapshot, two snapshots and the hand-made results."""
    monkeypatch.delenv("SB3_AVT_ZOO", raising=False)  # the default: the shipped zoo/meta
    monkeypatch.setenv("SB3_AVT_EPISODES", "1")
    monkeypatch.setenv("SB3_AVT_POINTS", "2")
    monkeypatch.setenv("SB3_AVT_RESULTS", str(results_dir))
    for var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        monkeypatch.setenv(var, "1")


def test_curriculum_notebook_runs_on_the_shipped_pool(notebook_env):
    """Its default pool holds the step-7M teacher that reads its own motion (issue 42: KeyError 'motion')."""
    from sb3_avt.evaluation.meta import curriculum_steps, meta_tracker_entry
    from sb3_avt.pool import open_pool

    zoo = open_pool("zoo/meta")
    assert "motion" in zoo.load_policy(meta_tracker_entry(zoo)).observation_space.spaces
    nb = _run("curriculum.ipynb")
    tables = _outputs(nb, "text/markdown")
    assert any(
        "snapshot step" in t and "SR (meta tracker)" in t and "SR (privileged follower)" in t for t in tables
    )
    last = curriculum_steps(zoo, 2)[-1]
    assert any(f"| {last:,} |" in t for t in tables)  # the pool's last snapshot
    assert len(_outputs(nb, "image/png")) >= 2  # the pool's curriculum and the stored one


def test_results_notebook_shows_our_rows_beside_the_paper(notebook_env):
    nb = _run("results.ipynb")
    tables = "\n".join(_outputs(nb, "text/markdown"))
    # the hand-made student row of Nav-2 beside the paper's 303 / 438 / 0.76, normalised by the teacher
    assert "| Ours (visual student, DAgger) | 303 | 438 | 0.76 | 181 ± 1 |" in tables
    assert "0.50 |" in tables and "not measured" in tables and "student/nav.json" in tables
    assert _outputs(nb, "image/png"), "no normalised-reward figure"


def test_results_notebook_runs_on_the_repository_results(monkeypatch):
    monkeypatch.delenv("SB3_AVT_RESULTS", raising=False)  # the default: ../results from notebooks/
    nb = _run("results.ipynb")
    tables = "\n".join(_outputs(nb, "text/markdown"))
    assert "| Ours (visual student, DAgger), cpu preset" in tables and "meta/meta_tracker.json" in tables


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_notebooks_are_stored_without_outputs(path):
    nb = nbformat.read(path, as_version=4)
    nbformat.validate(nb)
    for cell in nb.cells:
        if cell.cell_type == "code":
            assert cell.outputs == [] and cell.execution_count is None, f"{path.name}: clear the outputs"
            assert "def " not in cell.source and "class " not in cell.source, "notebooks hold no logic"
