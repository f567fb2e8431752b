"""The paper's figures as data, our results beside them, and the report of a results folder."""

from __future__ import annotations

import json
import re
import shutil
import warnings
from pathlib import Path

import pytest

from sb3_avt.evaluation.paper import (
    ABLATION,
    PAPER_TABLES,
    SIMPLE_ROOM,
    TRANSFER,
    Figures,
    budget_key,
    method,
    method_of,
    paper_normalised_reward,
    scene_of,
)
from sb3_avt.measure.metrics import EpisodeRecord, summarise
from sb3_avt.measure.results import save_results, write_json
from sb3_avt.measure.runner import EvaluationResult
from sb3_avt.report import main
from sb3_avt.reporting.comparison import (
    Measured,
    comparison_rows,
    measured_index,
    normalised_curves,
    normalised_reward,
)
from sb3_avt.reporting.results_readme import (
    ResultsFileWarning,
    collect_results,
    curriculum_markdown,
    report_markdown,
)

REPO = Path(__file__).resolve().parents[1]
PAPER_TEX = REPO.parent / "shared" / "paper" / "distraction_robust_avt.tex"
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def test_paper_tables_hold_the_spec_figures():
    assert SIMPLE_ROOM.figures("Ours", "Nav-4") == Figures(250, 401, 0.54)
    assert SIMPLE_ROOM.figures("Teacher", "nav-4") == Figures(407, 500, 1.00)
    assert SIMPLE_ROOM.figures("ATOM", "Nav-4") == Figures(103, 318, 0.38)
    assert ABLATION.figures("Ours", "Meta-2") == Figures(141, 396, 0.44)
    assert TRANSFER.figures("Ours", "Urban City") == Figures(227, 381, 0.51)
    assert TRANSFER.figures("Ours", "Parking Lot") == Figures(186, 331, 0.39)
    assert [c.setting for c in SIMPLE_ROOM.columns] == [f"nav-{k}" for k in range(5)]
    assert [c.key for c in TRANSFER.columns] == [("urban", "nav-4"), ("parking", "nav-2")]
    assert SIMPLE_ROOM.figures("SARL", "Nav-0") is not None and SIMPLE_ROOM.figures("nobody", "Nav-0") is None
    with pytest.raises(KeyError, match="Nav-5"):
        SIMPLE_ROOM.figures("Ours", "Nav-5")


def test_paper_normalised_reward_is_the_papers():
    # the paper's text: "in the four distractors room ... 0.61 vs. 0.25"
    assert paper_normalised_reward("Ours", "simple_room", "nav-4") == pytest.approx(0.61, abs=0.005)
    assert paper_normalised_reward("ATOM", "simple_room", "nav-4") == pytest.approx(0.25, abs=0.005)
    assert paper_normalised_reward("Teacher", "simple_room", "nav-0") == 1.0
    assert paper_normalised_reward("Ours", "urban", "nav-4") is None  # no teacher row there


def _tex_rows(text: str) -> dict[str, set[tuple[float, ...]]]:
    rows: dict[str, set[tuple[float, ...]]] = {}
    for line in text.splitlines():
        if "&" not in line or "\\\\" not in line:
            continue
        cells = [c.strip() for c in line.split("\\\\")[0].split("&")]
        name = re.sub(r"\\multicolumn\{\d+\}\{[^}]*\}\{(.*)\}", r"\1", cells[0]).strip()
        try:
            values = tuple(float(c.replace("\\bf", "").strip()) for c in cells[1:])
        except ValueError:
            continue  # a header row
        rows.setdefault(name, set()).add(values)
    return rows


@pytest.mark.skipif(not PAPER_TEX.is_file(), reason="the paper's LaTeX source is not beside the repository")
def test_transcription_matches_the_latex_source():
    tex = _tex_rows(PAPER_TEX.read_text())
    for table in PAPER_TABLES.values():
        for name, figures in table.rows.items():
            flat = tuple(v for f in figures for v in (f.AR, f.EL, f.SR))
            assert flat in tex.get(name, set()), f"{table.key}: row {name!r} differs from the paper"


def test_method_of_reads_metadata_then_the_file_name():
    assert method_of({"tracker": "privileged follower"}) == "follower"
    assert method_of({"tracker": "tracker/tracker-0002500000-ff92965b9726.zip"}) == "teacher"
    assert method_of({"tracker": "zoo/meta/tracker/tracker-0000100000-aa.zip"}) == "teacher"
    assert method_of({"tracker": "RecurrentPPO runs/distill/student.zip"}) == "ours"
    assert method_of({}, "baselines/csrt_nav.json") == "csrt"
    assert method_of({"tracker": "OpenCV KCF + box controller"}) == "kcf"
    assert method_of({"method": "w/o recurrent attention", "tracker": "student"}) == "no_attention"
    assert method_of({"tracker": "something else"}) == "something else"
    assert scene_of("Urban City") == "urban" and scene_of("parking_lot") == "parking"
    with pytest.raises(ValueError, match="valid"):
        scene_of("moon")


def _summary(ar: float, episodes: int = 4, failures: int = 1) -> dict:
    records = [
        EpisodeRecord(
            ar,
            500 if k >= failures else 120,
            k >= failures,
            None if k >= failures else "mislead",
            1.5,
            0,
            4,
            k,
        )
        for k in range(episodes)
    ]
    return summarise(records)


def test_comparison_rows_and_normalised_reward():
    measured = measured_index(
        [
            Measured("teacher", "simple_room", "nav-4", _summary(300.0)),
            Measured("ours", "simple_room", "nav-4", _summary(150.0)),
            Measured("follower", "simple_room", "nav-2", _summary(100.0)),
        ]
    )
    assert normalised_reward(measured, "ours", "simple_room", "nav-4") == pytest.approx(0.5)
    assert normalised_reward(measured, "follower", "simple_room", "nav-2") is None  # no teacher there
    rows = {r[0]: r for r in comparison_rows(SIMPLE_ROOM, "Nav-4", measured)}
    ours = rows["Ours (visual student, DAgger)"]
    assert ours[1:4] == ["250", "401", "0.54"] and ours[4] == "150" and ours[7] == "0.25"  # mislead
    assert ours[-2:] == ["0.61", "0.50"]
    assert rows["CSRT + box controller (two-stage)"][4] == "not measured"
    assert rows["ATOM (paper only)"][4] == "-"
    assert normalised_curves(measured) == {"teacher": [(4, 1.0)], "ours": [(4, 0.5)]}


def test_a_run_at_a_smaller_budget_is_its_methods_row_with_the_budget_beside_the_papers():
    """Issue 18: "w/o teacher-student" at the cpu budget sits in the ablation table under its own
    label; the paper's row stays "not measured"; SARL+ at that budget goes in the end-to-end rows."""
    key = budget_key("no_teacher", "cpu budget (77 min)")
    assert key == "no_teacher_student|cpu budget (77 min)"
    assert (
        method_of({"method": key}) == key and method_of({"method": "no_teacher | cpu budget (77 min)"}) == key
    )
    m = method(key)
    assert (m.name, m.group, m.paper, m.expected) == (
        "w/o teacher-student learning, cpu budget (77 min)",
        "ablation",
        None,
        ("ablation",),
    )
    sarl = budget_key("sarl+", "cpu budget (77 min)")
    measured = measured_index(
        [
            Measured("teacher", "simple_room", "nav-4", _summary(300.0)),
            Measured(key, "simple_room", "nav-4", _summary(60.0)),
            Measured(sarl, "simple_room", "nav-4", _summary(30.0)),
        ]
    )
    ablation = [r[0] for r in comparison_rows(ABLATION, "Nav-4", measured)]
    assert ablation.index("w/o teacher-student learning, cpu budget (77 min)") > ablation.index(
        "w/o recurrent attention"
    )
    rows = {r[0]: r for r in comparison_rows(ABLATION, "Nav-4", measured)}
    assert rows["w/o teacher-student learning"][4] == "not measured"  # the paper's row at its budget
    assert rows["w/o teacher-student learning, cpu budget (77 min)"][4] == "60"
    assert rows["w/o teacher-student learning, cpu budget (77 min)"][-1] == "0.20"
    assert "SARL+ (with 2 random distractors), cpu budget (77 min)" not in rows  # not an ablation
    room = {r[0]: r for r in comparison_rows(SIMPLE_ROOM, "Nav-4", measured)}
    assert room["SARL+ (with 2 random distractors), cpu budget (77 min)"][4] == "30"
    assert room["SARL+ (with 2 random distractors)"][4] == "not measured"
    with pytest.raises(ValueError, match=re.escape("budget 'a|b' invalid")):
        budget_key("sarl", "a|b")


def _hand_made_results(root: Path) -> None:
    records = [EpisodeRecord(200.0 + k, 500, True, None, 1.0, 0, 4, k) for k in range(3)]
    result = EvaluationResult("nav-4", records, summarise(records), {"env_kwargs": {"scene": "simple_room"}})
    save_results(
        [result], root / "student" / "nav.json", {"tracker": "RecurrentPPO student.zip", "command": "by hand"}
    )
    write_json(
        root / "meta" / "meta_tracker.json",
        {
            "tracker": "tracker/tracker-0000000100-abc.zip",
            "command": "by hand",
            "rows": {"Nav-4": _summary(400.0), "Meta-4": _summary(50.0)},
        },
    )
    write_json(
        root / "meta" / "curriculum.json",
        {
            "episodes": 2,
            "command": "by hand",
            "rows": [{"step": s, "tracker": "meta tracker", **_summary(100.0 + s)} for s in (0, 100)],
        },
    )
    (root / "broken").mkdir()
    (root / "broken" / "bad.json").write_text("{not json")
    write_json(root / "broken" / "old.json", {"format_version": 99, "results": {}})
    write_json(root / "adversarial" / "curves.json", {"curves": [1, 2, 3]})
    (root / "adversarial" / "adversarial.png").write_bytes(PNG_MAGIC)
    (root / "shipped.yaml").write_text(
        "format_version: 1\nmethods:\n"
        "  - {role: student, files: [student/nav.json], budget: by hand, readme: student/README.md}\n"
        "  - {role: teacher, files: [meta/meta_tracker.json], budget: by hand too}\n"
    )


def test_report_writes_the_readme_beside_the_paper_and_skips_unreadable_files(tmp_path, capsys):
    _hand_made_results(tmp_path)
    with pytest.warns(ResultsFileWarning) as caught:
        found = main(["--results", str(tmp_path)])
    messages = " ".join(str(w.message) for w in caught)
    assert "bad.json" in messages and "old.json" in messages and len(caught) == 2
    assert {f.name for f in found.skipped} == {"broken/bad.json", "broken/old.json"}
    kinds = {f.name: f.kind for f in found.files}
    assert kinds["adversarial/curves.json"] == "other" and kinds["meta/curriculum.json"] == "curriculum"

    readme = (tmp_path / "README.md").read_text()
    # our student's row of Nav-4 beside the paper's 250 / 401 / 0.54, with its budget
    assert "| Ours | the paper's | 412 / 500 / 1.00 |" in readme
    assert (
        "| **Ours (visual student, DAgger)** (shipped student) | by hand | - | - | - | - | 201 ± 1 / 500 / 1.00 |"
        in readme
    )
    assert (
        "| **Teacher (meta tracker, grounded state)** (shipped teacher) | by hand too | - | - | - | - | 400 "
        in readme
    )
    # normalised by the shipped teacher (201 / 400), mislead / lost / Freq before it
    assert re.search(
        r"\| Ours \(visual student, DAgger\) \(student\) \| [0-9.]+ / [0-9.]+ / [0-9.]+ / 0\.50 \|",
        readme,
    )
    assert "Meta-2" in readme and "Urban City" in readme and "Parking Lot" in readme
    assert "broken/bad.json" in readme  # listed as skipped
    assert "| Teacher (meta tracker, grounded state) [by hand too], simple_room, meta-4 | 50.0 |" in readme
    assert "python -m sb3_avt.evaluate_meta" in readme  # how the JSON is made
    assert "`meta/meta_tracker.json`" in (tmp_path / "files.md").read_text()  # every file, with its command
    assert "![adversarial](adversarial/adversarial.png)" in readme
    assert (
        "meta/curriculum.png" in readme
        and (tmp_path / "meta" / "curriculum.png").read_bytes()[:8] == PNG_MAGIC
    )
    assert (tmp_path / "normalised_reward.png").read_bytes()[:8] == PNG_MAGIC
    printed = capsys.readouterr().out
    assert "| 250 | 401 | 0.54 |" in printed and "2 skipped" in printed


def test_report_help_and_bad_arguments(tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["--help"])
    assert exit_info.value.code == 0
    assert "evaluate_meta" in capsys.readouterr().out
    with pytest.raises(SystemExit):
        main(["--results", str(tmp_path / "missing")])
    with pytest.raises(SystemExit):
        main(["--results", str(tmp_path), "--method", "no-equals-sign"])


def test_method_option_overrides_the_metadata(tmp_path):
    _hand_made_results(tmp_path)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ResultsFileWarning)
        found = collect_results(tmp_path, {"student/nav.json": "no_attention"})
    assert ("no_attention", "simple_room", "nav-4") in found.index()


def test_curriculum_markdown_has_a_row_per_snapshot():
    rows = [{"step": s, "tracker": t, **_summary(10.0)} for s in (0, 250_000) for t in ("a", "b")]
    text = curriculum_markdown(rows)
    assert "| snapshot step | SR (a) |" in text and "| 250,000 |" in text and len(text.splitlines()) == 4


def test_the_repository_results_are_read(tmp_path):
    """The results committed under results/ parse: the meta tracker is the teacher, the follower is found."""
    if not (REPO / "results" / "meta" / "meta_tracker.json").is_file():
        pytest.skip("no committed meta-stage results")
    shutil.copytree(REPO / "results", tmp_path / "results", ignore=shutil.ignore_patterns("*.png", "*.md"))
    found = collect_results(tmp_path / "results")
    index = found.index()
    assert ("teacher", "simple_room", "nav-4") in index and ("teacher", "simple_room", "meta-2") in index
    if (REPO / "results" / "follower" / "nav.json").is_file():
        assert ("follower", "simple_room", "nav-0") in index
    assert json.loads((REPO / "results" / "meta" / "meta_tracker.json").read_text())["rows"]


def test_scene_prefixed_settings_are_read_with_their_scene(tmp_path):
    records = [EpisodeRecord(100.0, 500, True, None, 1.0, 0, 4, 0)]
    result = EvaluationResult("urban/nav-4", records, summarise(records), {})
    save_results([result], tmp_path / "baselines" / "csrt_transfer.json", {"tracker": "csrt"})
    found = collect_results(tmp_path)
    assert [(m.method, m.scene, m.setting) for m in found.measured] == [("csrt", "urban", "nav-4")]


def test_failure_videos_are_listed_and_kept_out_of_the_tables(tmp_path):
    folder = tmp_path / "videos" / "meta"
    folder.mkdir(parents=True)
    record = {"failure": "lost", "seed": 16, "length": 146, "episode_return": 3.0}
    entry = {"video": "nav-0_lost_seed16.mp4", "top_down": "nav-0_lost_seed16.png", "record": record}
    (folder / "index.json").write_text(json.dumps({"nav-0": [{**entry, "reproduced": True}]}))
    (folder / "nav-0_lost_seed16.png").write_bytes(PNG_MAGIC)
    (tmp_path / "videos" / "stray.json").write_text("{}")
    with pytest.warns(ResultsFileWarning, match="stray.json"):
        found = collect_results(tmp_path)
    assert found.videos == [("videos/meta", {"nav-0": [{**entry, "reproduced": True}]})]
    assert found.plots == [] and not found.measured
    readme = report_markdown(found, plot=None)
    assert (
        "| videos/meta | nav-0 | lost seed 16 EL 146 [mp4](videos/meta/nav-0_lost_seed16.mp4) "
        "[png](videos/meta/nav-0_lost_seed16.png) |" in readme
    )


def test_results_under_the_pixel_rule_are_a_method_of_their_own(tmp_path):
    from sb3_avt.measure.metrics import EpisodeRecord, summarise
    from sb3_avt.measure.results import save_results

    records = [EpisodeRecord(300.0, 500, True, None, 0.5, 0, 2, seed=i) for i in range(2)]
    result = EvaluationResult("nav-2", records, summarise(records), {"env_kwargs": {"visibility": "pixels"}})
    meta = {"tracker": "privileged follower", "env_kwargs": {"visibility": "pixels"}}
    save_results({"nav-2": result}, tmp_path / "follower" / "nav_pixels.json", meta)
    found = collect_results(tmp_path)
    assert [m.method for m in found.measured] == [
        "Privileged follower (grounded state, ours only) [pixels visibility]"
    ]
    # its own, labelled row: it never stands in for the default rule's follower row
    assert (
        "| [follower](follower/) | Privileged follower (grounded state, ours only) [pixels visibility] | - | - | 1.00 |"
        in (report_markdown(found, plot=None))
    )


def test_results_under_the_players_collision_rule_are_a_method_of_their_own(tmp_path):
    records = [EpisodeRecord(300.0, 500, True, None, 0.5, 0, 2, seed=i) for i in range(2)]
    kwargs = {"visibility": "cone", "collision": "players"}
    result = EvaluationResult("nav-2", records, summarise(records), {"env_kwargs": kwargs})
    save_results(
        {"nav-2": result}, tmp_path / "follower" / "nav.json", {"tracker": "follower", "env_kwargs": kwargs}
    )
    default = {"visibility": "rays", "collision": "contact"}
    save_results(
        {"nav-2": result},
        tmp_path / "follower" / "nav_default.json",
        {"tracker": "follower", "env_kwargs": default},
    )
    assert sorted(m.method for m in collect_results(tmp_path).measured) == [
        "Privileged follower (grounded state, ours only) [cone visibility, players collisions]",
        "follower",
    ]


def test_the_folders_notes_come_after_the_header(tmp_path):
    _hand_made_results(tmp_path)
    (tmp_path / "notes.md").write_text("The student rows wait for a GPU.\n")
    with pytest.warns(ResultsFileWarning):
        main(["--results", str(tmp_path)])
    readme = (tmp_path / "README.md").read_text()
    notes = readme.index("The student rows wait for a GPU.")
    assert readme.index("## The shipped methods beside the paper") < readme.index("## Where the tables stand")
    assert readme.index("## Where the tables stand") < notes < readme.index("## How each file is made")
    assert "notes.md" not in readme[readme.index("## Files read") :]  # not a results file


def test_the_shared_cells_and_tables():
    """One 'value ± se' cell and one Markdown table builder serve every report (issue 15)."""
    from sb3_avt.reporting.tables import markdown_table, value_se

    assert value_se(0.5, "{:.2f}", 0.05) == "0.50 ± 0.05"
    assert value_se(261.4, "{:.0f}") == "261" and value_se(None) == "-"
    assert value_se(1.0, "{:.2f}", 0.0) == "1.00"  # a zero standard error is not shown
    assert markdown_table(["a", "b"], [["1", "2"]]).splitlines() == ["| a | b |", "|---|---|", "| 1 | 2 |"]


def test_the_normalised_reward_legend_leaves_the_panel_clear_when_it_is_long():
    """With the repository's many trackers the left panel's legend goes below the panels (one
    entry per curve, none over a panel); with a few it stays inside, as before."""
    import matplotlib.pyplot as plt

    from sb3_avt.reporting.comparison import LEGEND_INSIDE, plot_normalised_reward

    found = collect_results(REPO / "results")
    curves = normalised_curves(found.measured)
    assert len(curves) > LEGEND_INSIDE
    fig = plot_normalised_reward(found.measured)
    fig.canvas.draw()
    (legend,) = fig.legends
    assert len(legend.get_texts()) == len(curves)
    box = legend.get_window_extent()
    assert box.y0 >= 0  # all of it inside the figure
    for ax in fig.axes:
        assert box.y1 < ax.get_window_extent().y0
        assert ax.get_legend() is None or ax is fig.axes[1]  # the paper's panel keeps its own
    looks = [(ln.get_color(), ln.get_linestyle(), ln.get_marker()) for ln in fig.axes[0].get_lines()]
    assert len(set(looks)) == len(looks) == len(curves)  # no two curves drawn alike (issue 42)
    plt.close(fig)
    few = found.measured[:3]
    fig = plot_normalised_reward(few)
    assert not fig.legends
    plt.close(fig)


# issue 42: the report leads with the shipped methods beside the paper; the rest is history
OLD_README_LINES = 684  # results/README.md before issue 42


def _repository_report() -> tuple[str, list]:
    from sb3_avt.reporting.shipped import load_shipped, shipped_rows

    found = collect_results(REPO / "results")
    rows = shipped_rows(load_shipped(REPO / "results"), found.measured)
    return report_markdown(found, shipped=rows), rows


def _section(text: str, heading: str) -> str:
    start = text.index(heading)
    end = text.find("\n## ", start + len(heading))
    return text[start : end if end > 0 else None]


def test_the_first_section_lists_only_the_shipped_methods_and_the_papers_rows():
    from sb3_avt.evaluation.paper import PAPER_TABLES

    text, rows = _repository_report()
    assert text.index("## The shipped methods beside the paper") < text.index("## Where the tables stand")
    first = _section(text, "## The shipped methods beside the paper")
    paper = {name for t in PAPER_TABLES.values() for name in t.rows}
    shipped = {f"**{r.name}** (shipped {r.role})" for r in rows}
    for table in first.split("### ")[1:4]:  # one per paper table
        names = [
            line.split(" | ")[0][2:]
            for line in table.splitlines()
            if line.startswith("| ") and "---" not in line
        ]
        assert names[0] == "method" and set(names[1:]) <= paper | shipped
        assert paper & set(names) and shipped & set(names)
    for later in ("step-7M teacher", "CPU pilot", "wide-looks", "v4", "visibility]", "Random actions"):
        assert later not in first, later  # history rows stay in the history
    answer = first.split("\n\n")[2]  # the first screen: the paper's student beside the shipped one
    assert (
        "the paper's student, Ours" in answer and "**shipped student**" in answer and "Parking Lot" in answer
    )


def test_every_shipped_method_has_a_budget_label_wherever_its_rows_appear():
    from sb3_avt.reporting.shipped import ROLES, ShippedMethod

    text, rows = _repository_report()
    assert {r.role for r in rows} == set(ROLES) and all(r.measured for r in rows)
    first = _section(text, "## The shipped methods beside the paper")
    for r in rows:
        assert r.entry.budget.strip()
        for line in first.splitlines():
            if line.startswith(f"| **{r.name}** (shipped"):
                assert f"| {r.entry.budget} |" in line
    with pytest.raises(ValueError, match="budget"):
        ShippedMethod.from_dict({"role": "student", "files": ["a.json"], "budget": " "})
    with pytest.raises(ValueError, match="valid"):
        ShippedMethod.from_dict({"role": "champion", "files": ["a.json"], "budget": "x"})
    with pytest.raises(ValueError, match="lacks"):
        ShippedMethod.from_dict({"role": "baseline", "files": ["a.json"]})


def test_the_report_is_at_most_half_its_old_length():
    text, _ = _repository_report()
    assert len(text.splitlines()) <= OLD_README_LINES // 2
    assert len((REPO / "results" / "README.md").read_text().splitlines()) <= OLD_README_LINES // 2


def test_the_history_section_is_last_and_links_every_study_folder():
    from sb3_avt.reporting.results_readme import HISTORY

    text, _ = _repository_report()
    history = _section(text, HISTORY)
    assert text.index(HISTORY) > text.index("## Failure videos")
    for readme in (REPO / "results").glob("*/README.md"):
        assert f"]({readme.parent.name}/README.md)" in history, readme.parent.name
    assert "cpu preset from the step-7M teacher" in history and "CPU pilot" in history


def test_the_sr_figure_is_written_and_its_best_baseline_is_computed_from_the_shipped_ones(tmp_path):
    from sb3_avt.reporting.headline import SR_PLOT, best_baseline, columns
    from sb3_avt.reporting.shipped import ShippedListWarning, load_shipped, shipped_rows

    _hand_made_results(tmp_path)
    for name, ar, failures in (("csrt", 100.0, 2), ("kcf", 50.0, 3)):
        records = [
            EpisodeRecord(ar, 500, k >= failures, None if k >= failures else "lost", 1.0, 0, 4, k)
            for k in range(4)
        ]
        result = EvaluationResult("nav-4", records, summarise(records), {})
        save_results([result], tmp_path / "baselines" / f"{name}_nav.json", {"tracker": name})
    with (tmp_path / "shipped.yaml").open("a") as f:
        f.write("  - {role: baseline, files: [baselines/kcf_*.json], budget: no training}\n")
    with pytest.warns(ResultsFileWarning):
        main(["--results", str(tmp_path), "--quiet"])
    assert (tmp_path / SR_PLOT).read_bytes()[:8] == PNG_MAGIC
    readme = (tmp_path / "README.md").read_text()
    assert f"![SR by setting: shipped student, teacher and best baseline]({SR_PLOT})" in readme
    nav4 = next(c for c in columns() if c.setting == "nav-4")
    found = collect_results(tmp_path)
    rows = shipped_rows(load_shipped(tmp_path), found.measured)
    assert best_baseline(rows, nav4)[0].name.startswith("KCF")  # the only shipped baseline
    # adding a shipped baseline is one entry, and the best is the shipped one of highest SR
    with (tmp_path / "shipped.yaml").open("a") as f:
        f.write("  - {role: baseline, files: [baselines/csrt_*.json], budget: no training}\n")
        f.write("  - {role: baseline, files: [baselines/nanotrack_*.json], budget: not yet}\n")
    with pytest.warns(ShippedListWarning, match="nanotrack"):
        rows = shipped_rows(load_shipped(tmp_path), found.measured)
    assert best_baseline(rows, nav4)[0].name.startswith("CSRT")
    assert best_baseline(rows, columns()[0]) is None  # no shipped baseline in Nav-0


def test_results_in_a_room_with_random_obstacles_or_looks_are_a_method_of_their_own(tmp_path):
    """Issue 39: the planner's obstacle-room rows never stand in for its plain-room row."""
    PLANNER = "Privileged planner: the follower + A* around the map (grounded state and map, ours only)"
    records = [EpisodeRecord(300.0, 500, True, None, 0.5, 0, 2, seed=i) for i in range(2)]
    for name, kwargs in (
        ("plain", {}),
        ("obstacles", {"random_obstacles": 4}),
        ("range", {"random_obstacles": [0, 6], "augment": True, "augment_looks": "wide"}),
        ("looks", {"augment": True, "augment_looks": "scene"}),
    ):
        result = EvaluationResult("nav-2", records, summarise(records), {"env_kwargs": kwargs})
        meta = {"tracker": "privileged planner", "env_kwargs": kwargs}
        save_results({"nav-2": result}, tmp_path / "planner" / f"{name}.json", meta)
    assert sorted(m.method for m in collect_results(tmp_path).measured) == [
        PLANNER + " [+0-6 random obstacles, random wide looks and light]",
        PLANNER + " [+4 random obstacles]",
        PLANNER + " [random looks and light]",
        "planner",
    ]
