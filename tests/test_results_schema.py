"""The results files' schema (issue 15, item 4): one typed document per kind, versioned, and every
file the project wrote before the schema still reads."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from sb3_avt.measure.metrics import EpisodeRecord
from sb3_avt.measure.results import (
    DOCUMENTS,
    FORMAT_VERSION,
    AdversarialFile,
    CurriculumFile,
    GainsFile,
    NotAResultsFileError,
    SettingsFile,
    TableFile,
    VideoIndex,
    read_document,
    upgrade,
)
from sb3_avt.measure.runner import EvaluationResult

RESULTS = Path(__file__).parents[1] / "results"
SUMMARY = {"AR": 250.0, "EL": 480.0, "SR": 0.9, "episodes": 10}


def _record() -> EpisodeRecord:
    return EpisodeRecord(
        **{**{f: 0 for f in EpisodeRecord.__dataclass_fields__}, "failure": None, "success": True}
    )


DOCS = [
    SettingsFile(
        {"command": "python -m sb3_avt.evaluate"},
        {"nav-0": EvaluationResult("nav-0", [_record()], SUMMARY, {})},
    ),
    TableFile({"Nav-0": SUMMARY}, method="teacher", tracker="t.zip", collision="players", extra={"step": 5}),
    CurriculumFile([{"step": 0, "tracker": "follower", **SUMMARY}], episodes=10, extra={"command": "c"}),
    AdversarialFile("c", "abc", "zoo/meta", {"seeds": [0]}, {"meta": {"curves": []}}),
    GainsFile({"kcf": {"gains": {"p_linear": 1.0}, "params": {}}}),
    VideoIndex({"nav-1": [{"video": "a.mp4", "top_down": "a.png", "record": {}}]}),
]


@pytest.mark.parametrize("document", DOCS, ids=lambda d: d.KIND)
def test_every_kind_round_trips_through_its_file(document, tmp_path):
    path = tmp_path / "index.json"
    document.write(path)
    data = json.loads(path.read_text())
    assert data["format_version"] == FORMAT_VERSION and data["kind"] == document.KIND
    again = read_document(path)
    assert type(again) is type(document) and again.to_dict() == document.to_dict()
    assert set(DOCUMENTS) == {d.KIND for d in DOCS}


def test_the_layouts_written_before_the_schema_read_as_version_1(tmp_path):
    legacy = {
        "settings": {"format_version": 1, "metadata": {}, "results": {}},
        "table": {"tracker": "t.zip", "method": "teacher", "rows": {"Nav-0": SUMMARY}, "command": "c"},
        "curriculum": {"episodes": 4, "rows": [{"step": 0, "tracker": "f", "SR": 1.0}], "commands": ["c"]},
        "adversarial": {
            "format_version": 1,
            "command": "c",
            "git_revision": "r",
            "zoo": "z",
            "config": {},
            "trackers": {},
        },
        "gains": {"kcf": {"gains": {"p_linear": 1.0}, "params": {}}},
        "videos": {"nav-1": [{"video": "a.mp4", "top_down": "a.png", "record": {}}]},
    }
    for kind, data in legacy.items():
        path = tmp_path / kind / "index.json"
        path.parent.mkdir()
        path.write_text(json.dumps(data))
        document = read_document(path)
        assert kind == document.KIND
    table = read_document(tmp_path / "table" / "index.json")
    assert isinstance(table, TableFile) and table.collision == "contact" and table.all_commands == ["c"]
    assert GainsFile.read(tmp_path / "gains" / "index.json").trackers["kcf"]["gains"] == {"p_linear": 1.0}


def test_bad_files_get_one_clear_error():
    with pytest.raises(ValueError, match="format_version 2 not supported; valid: 1"):
        upgrade({"format_version": 2, "kind": "table", "rows": {}})
    with pytest.raises(ValueError, match="unknown results kind 'plots'"):
        upgrade({"format_version": 1, "kind": "plots"})
    with pytest.raises(NotAResultsFileError, match="not a results file"):
        upgrade({"interactions": 5})
    with pytest.raises(ValueError, match="a 'table' file, not 'curriculum'"):
        CurriculumFile.from_dict(TableFile({"Nav-0": SUMMARY}).to_dict())
    with pytest.raises(ValueError, match="table file without \\['rows'\\]"):
        TableFile.from_dict({"format_version": 1, "kind": "table"})
    with pytest.raises(ValueError, match="'rows' is not a mapping of settings to summaries"):
        TableFile.of({"rows": {"Nav-0": {"SR": 1}}})
    with pytest.raises(ValueError, match="extra keys \\['rows'\\] are fields"):
        TableFile({"Nav-0": SUMMARY}, extra={"rows": 1}).to_dict()


def test_every_results_file_of_the_project_reads():
    """What is committed under results/ is data of the schema (or none of its kinds, e.g. a run record)."""
    kinds = {}
    for path in sorted(RESULTS.rglob("*.json")):
        try:
            kinds[path.relative_to(RESULTS).as_posix()] = read_document(path).KIND
        except NotAResultsFileError:
            continue
    assert {"settings", "table", "curriculum", "adversarial", "gains", "videos"} <= set(kinds.values())
