"""The results folder as one report: every results file found, laid beside the paper's tables.

:func:`collect_results` reads the JSON files under ``results/`` that the stage entry points write
(it never trains nor evaluates):

- :func:`~sb3_avt.measure.results.save_results` files (``python -m sb3_avt.evaluate``, the
  two-stage baselines, ...): one :class:`~sb3_avt.reporting.comparison.Measured` per setting;
- the meta tracker's table of ``python -m sb3_avt.evaluate_meta`` (``meta_tracker.json``,
  ``{"tracker": ..., "rows": {"Nav-0": summary, ...}}``);
- curriculum files of ``evaluate_meta`` (``curriculum.json``, ``{"rows": [{"step", "tracker", ...}]}``).

Files it cannot read are skipped with a :class:`ResultsFileWarning`; JSON of other shapes (e.g.
training curves) is listed, not parsed. :func:`write_report` writes ``README.md`` (every paper
table beside ours, the curriculum, links to the plots present) and ``normalised_reward.png``.
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sb3_avt.common.config_io import write_atomic
from sb3_avt.evaluation.paper import (
    method,
    method_of,
    scene_of,
)
from sb3_avt.measure.results import (
    CurriculumFile,
    NotAResultsFileError,
    SettingsFile,
    TableFile,
    VideoIndex,
    read_document,
)
from sb3_avt.measure.runner import Setting
from sb3_avt.reporting.comparison import Measured, measured_index, plot_normalised_reward
from sb3_avt.reporting.headline import SR_PLOT, headline_section, plot_sr_by_setting
from sb3_avt.reporting.history import folder_of, history_rows, history_table, study_folders_markdown
from sb3_avt.reporting.meta_readme import plot_curriculum
from sb3_avt.reporting.shipped import ShippedRow, load_shipped, shipped_rows
from sb3_avt.reporting.tables import markdown_table, value_se

README = "README.md"
#: A hand-written note in the results folder that the report shows after its header.
NOTES = "notes.md"
NORMALISED_PLOT = "normalised_reward.png"
#: Every file the report read, with the commands that made it (the README has one row per folder).
FILES = "files.md"
HISTORY = "## History: earlier recipes, continuations and other studies"
#: The folder of failure videos (``--videos results/videos/...``), read for their indexes only.
VIDEOS = "videos"
DEFAULT_SCENE = "simple_room"

#: How each stage makes its JSON (the report only reads them).
STAGE_COMMANDS = (
    (
        "meta tracker (teacher): Nav-0..4, Meta-2; pool curriculum",
        "python -m sb3_avt.evaluate_meta --zoo zoo/meta --out results/meta",
        "`meta/meta_tracker.json`, `meta/curriculum.json`, `meta/curriculum.png`",
    ),
    (
        "privileged follower, or any checkpoint, in Nav-x",
        "python -m sb3_avt.evaluate --tracker follower --episodes 100 --out results/follower/nav.json",
        "`follower/nav.json` (`--model CKPT` or `--zoo POOL` for others; `--scene urban --settings nav-4`"
        " and `--scene parking --settings nav-2` for the transfer table)",
    ),
    (
        "a pool's visual student, its ablations, a visual RL baseline: every column the paper lists it in",
        "python -m sb3_avt.evaluate_tracker --zoo zoo/meta --tracker student --out results/student",
        "`student/ours_<scene>.json` (`--ablation no_attention` etc. for the ablations; `--zoo "
        "zoo/baselines/sarl --tracker latest --opponents zoo/meta` for a visual RL pool: `<method>_<scene>.json`)",
    ),
    (
        "two-stage baselines (OpenCV CSRT / KCF / MIL + box controller)",
        "python -m sb3_avt.evaluate_baselines --tracker csrt --suite nav --out results/baselines",
        "`baselines/*.json` (save_results format; the tracker named in the metadata; `--suite transfer`)",
    ),
    (
        "two-stage NanoTrack and the oracle box + follow controller (issue 40)",
        "python -m sb3_avt.evaluate_baselines --tracker nanotrack --controller follow --seed 9000000 "
        "--out results/baselines",
        "`baselines/<tracker>_follow_<suite>.json` (`--tracker oracle`; `--nanotrack-weights DIR` or "
        "`$SB3_AVT_NANOTRACK`: NanoTrack's ONNX files, not shipped)",
    ),
    (
        "adversarial testing (frozen tracker vs. learning target and distractors)",
        "python -m sb3_avt.adversarial_test --tracker meta --tracker follower --zoo zoo/meta",
        "`adversarial/adversarial.json`, `adversarial/adversarial.png`",
    ),
    (
        "this report",
        "python -m sb3_avt.report --results results",
        "`README.md`, `normalised_reward.png`",
    ),
)


class ResultsFileWarning(UserWarning):
    """A file under the results folder could not be read and was skipped."""


@dataclass
class ResultsFile:
    """What :func:`collect_results` made of one JSON file.

    Attributes:
        name: the path relative to the results folder.
        kind: ``"results"``, ``"meta_table"``, ``"curriculum"``, ``"other"`` or ``"skipped"``.
        method: the method key of its rows (tables only).
        tracker: the file's description of the tracker.
        settings: ``"scene/setting"`` of each row read.
        commands: the commands that made it, as its metadata records them.
        note: why it was skipped, or what it is.
    """

    name: str
    kind: str
    method: str | None = None
    tracker: str = ""
    settings: list[str] = field(default_factory=list)
    commands: list[str] = field(default_factory=list)
    note: str = ""


@dataclass
class Curriculum:
    """Rows of a curriculum file (one per snapshot step and tracker) and where its plot is."""

    name: str
    rows: list[dict[str, Any]]
    episodes: Any = None
    plot: str | None = None


@dataclass
class CollectedResults:
    """Everything found under a results folder.

    Attributes:
        root: the folder.
        measured: one entry per tracker, scene and setting read.
        files: one entry per JSON file, in path order.
        curricula: the curriculum files.
        plots: PNG files found (relative paths), the report's own and the videos' excluded.
        videos: per ``videos/**/index.json`` (written by :mod:`sb3_avt.evaluation.videos`), its
            folder (relative) and its entries keyed by setting.
    """

    root: Path
    measured: list[Measured] = field(default_factory=list)
    files: list[ResultsFile] = field(default_factory=list)
    curricula: list[Curriculum] = field(default_factory=list)
    plots: list[str] = field(default_factory=list)
    videos: list[tuple[str, dict[str, list[dict[str, Any]]]]] = field(default_factory=list)

    @property
    def skipped(self) -> list[ResultsFile]:
        """The files that could not be read."""
        return [f for f in self.files if f.kind == "skipped"]

    def index(self) -> dict[tuple[str, str, str], Measured]:
        """:func:`~sb3_avt.reporting.comparison.measured_index` of :attr:`measured`."""
        return measured_index(self.measured)


def _scene(*candidates: Any) -> str:
    for c in candidates:
        if c:
            return scene_of(c)
    return DEFAULT_SCENE


def _is_summary(value: Any) -> bool:
    return isinstance(value, Mapping) and "AR" in value


def _commands(meta: Mapping[str, Any]) -> list[str]:
    out = [str(c) for c in meta.get("commands", []) if c]
    if meta.get("command") and str(meta["command"]) not in out:
        out.insert(0, str(meta["command"]))
    return out


def _read_results(
    document: SettingsFile, name: str, chosen: str | None, out: CollectedResults, entry: ResultsFile
) -> None:
    results, meta = document.results, document.metadata
    entry.kind, entry.tracker, entry.commands = "results", str(meta.get("tracker", "")), _commands(meta)
    env_kwargs = meta.get("env_kwargs") or {}
    entry.method = chosen or _under_rule(
        method_of(meta, name),
        env_kwargs.get("visibility"),
        env_kwargs.get("collision"),
        _world_of(env_kwargs),
    )
    file_scene = (meta.get("env_kwargs") or {}).get("scene") or meta.get("scene")
    for key, result in results.items():
        # keys and settings may carry the scene as a prefix, e.g. "urban/nav-4" (the baselines' transfer files)
        prefix, _, bare = str(result.setting or key).rpartition("/")
        setting = Setting.parse(bare).name
        scene = _scene((result.config.get("env_kwargs") or {}).get("scene"), prefix, file_scene)
        out.measured.append(Measured(entry.method, scene, setting, result.summary, name, entry.tracker))
        entry.settings.append(f"{scene}/{setting}")


def _world_of(env_kwargs: Mapping[str, Any]) -> list[str]:
    """What a results file's games add to the scene: random obstacles, random looks and light."""
    world = []
    obstacles = env_kwargs.get("random_obstacles") or 0
    if obstacles not in (0, [0, 0]):
        count = "-".join(map(str, obstacles)) if isinstance(obstacles, list) else str(obstacles)
        world.append(f"+{count} random obstacles")
    if env_kwargs.get("augment"):
        world.append(f"random {'wide ' if env_kwargs.get('augment_looks') == 'wide' else ''}looks and light")
    return world


def _under_rule(key: str, visibility: Any, collision: Any = None, world: Sequence[str] = ()) -> str:
    """Results under another "in view" rule than the default rays, or another collision rule than
    the default contact, or in a scene changed by random obstacles or looks (``world``), are a
    method of their own (a row labelled with them), so that they never stand in for the default
    rules' row in the scene as the paper has it."""
    rules = list(world)
    if visibility not in (None, "rays"):
        rules.append(f"{visibility} visibility")
    if collision not in (None, "contact"):
        rules.append(f"{collision} collisions")
    return f"{method(key).name} [{', '.join(rules)}]" if rules else key


def _read_meta_table(
    table: TableFile, name: str, chosen: str | None, out: CollectedResults, entry: ResultsFile
) -> None:
    meta = {**table.extra, "method": table.method, "tracker": table.tracker}
    entry.kind, entry.tracker, entry.commands = "meta_table", table.tracker, table.all_commands
    entry.method = chosen or _under_rule(method_of(meta, name), table.visibility, table.collision)
    scene = _scene(table.scene)
    parsed = [(Setting.parse(k).name, s) for k, s in table.rows.items()]  # all or nothing
    for setting, summary in parsed:
        out.measured.append(Measured(entry.method, scene, setting, summary, name, entry.tracker))
        entry.settings.append(f"{scene}/{setting}")


def read_measured(path: str | Path, method: str | None = None) -> list[Measured]:
    """The rows of one results file (``evaluate``'s or ``evaluate_meta``'s table), read as the report
    reads them (scene and setting from the file, the method from its metadata unless ``method``).

    Raises:
        ValueError: the file holds no such rows (e.g. a curriculum or an adversarial test's file).
        OSError: it cannot be read.
    """
    path = Path(path)
    out = CollectedResults(path.parent)
    entry = _read_one(path, path.name, method, out)
    if entry.kind not in ("results", "meta_table") or not out.measured:
        raise ValueError(
            f"{path} has no evaluation rows (a {entry.kind} file); valid: a file of evaluate or evaluate_meta"
        )
    return out.measured


def _read_one(path: Path, name: str, chosen: str | None, out: CollectedResults) -> ResultsFile:
    entry = ResultsFile(name, "other")
    try:
        document = read_document(path)
    except NotAResultsFileError:
        document = None
    if isinstance(document, SettingsFile):
        _read_results(document, name, chosen, out, entry)
    elif isinstance(document, TableFile) and document.rows:
        _read_meta_table(document, name, chosen, out, entry)
    elif isinstance(document, CurriculumFile):
        entry.kind, entry.commands = "curriculum", document.all_commands
        entry.tracker = ", ".join(dict.fromkeys(str(r["tracker"]) for r in document.rows))
        plot = path.with_suffix(".png")
        out.curricula.append(
            Curriculum(
                name,
                document.rows,
                document.episodes,
                plot.relative_to(out.root).as_posix() if plot.is_file() else None,
            )
        )
    else:  # the adversarial test's and the tuner's files, and JSON that is no results file
        entry.note = "not a results table"
    return entry


def collect_results(root: str | os.PathLike, methods: Mapping[str, str] | None = None) -> CollectedResults:
    """Read every JSON file under ``root`` (recursively, hidden folders excluded).

    Args:
        root: the results folder, e.g. ``"results"``.
        methods: method keys for given files (paths relative to ``root``), overriding what
            :func:`~sb3_avt.evaluation.paper.method_of` reads from their metadata.

    Returns:
        What was found; unreadable files are listed with ``kind="skipped"``.

    Warns:
        ResultsFileWarning: for each file that is not valid JSON, has an unsupported format
            version, or whose rows do not parse.

    Raises:
        FileNotFoundError: ``root`` is not a folder.
    """
    root = Path(root)
    if not root.is_dir():
        raise FileNotFoundError(f"results folder {root} does not exist; run the stage evaluations first")
    out = CollectedResults(root)
    methods = dict(methods or {})
    for path in sorted(root.rglob("*.json")):
        name = path.relative_to(root).as_posix()
        if any(part.startswith(".") for part in Path(name).parts):
            continue
        if Path(name).parts[0] == VIDEOS:
            _read_video_index(path, name, out)
            continue
        kept = len(out.measured)
        try:
            entry = _read_one(path, name, methods.pop(name, None), out)
        except (OSError, ValueError, KeyError, TypeError, AttributeError) as e:
            del out.measured[kept:]  # a file counts whole or not at all
            reason = f"{type(e).__name__}: {e}"
            warnings.warn(f"{root / name}: skipped ({reason})", ResultsFileWarning, stacklevel=2)
            entry = ResultsFile(name, "skipped", note=reason)
        out.files.append(entry)
    if methods:
        warnings.warn(
            f"--method given for files not found: {sorted(methods)}", ResultsFileWarning, stacklevel=2
        )
    out.plots = sorted(
        p.relative_to(root).as_posix()
        for p in root.rglob("*.png")
        if (p.name not in (NORMALISED_PLOT, SR_PLOT) or p.parent != root)
        and p.relative_to(root).parts[0] != VIDEOS
    )
    return out


def _read_video_index(path: Path, name: str, out: CollectedResults) -> None:
    """A failure-video index (``setting -> entries``); anything else under ``videos/`` is skipped."""
    try:
        if path.name != "index.json":
            raise ValueError("not a video index (videos/**/index.json written by --videos)")
        index = VideoIndex.read(path).settings
    except (OSError, ValueError, KeyError, TypeError) as e:
        reason = f"{type(e).__name__}: {e}"
        warnings.warn(f"{out.root / name}: skipped ({reason})", ResultsFileWarning, stacklevel=3)
        out.files.append(ResultsFile(name, "skipped", note=reason))
        return
    out.videos.append((Path(name).parent.as_posix(), index))
    out.files.append(ResultsFile(name, "videos", settings=list(index)))


def curriculum_markdown(rows: Sequence[Mapping[str, Any]]) -> str:
    """Snapshot by snapshot: each tracker's SR, mislead, lost, and the distractors in its view (Freq).

    Args:
        rows: :func:`~sb3_avt.evaluation.meta.curriculum` rows (``step``, ``tracker`` and a summary).
    """
    trackers = list(dict.fromkeys(str(r["tracker"]) for r in rows))
    by_key = {(r["step"], str(r["tracker"])): r for r in rows}
    header = ["snapshot step"] + [f"{k} ({t})" for t in trackers for k in ("SR", "mislead", "lost", "Freq")]
    lines = []
    for step in sorted({r["step"] for r in rows}):
        cells = [f"{step:,}"]
        for t in trackers:
            r = by_key.get((step, t), {})
            cells += [
                value_se(r.get("SR"), "{:.2f}", r.get("SR_se")),
                value_se(r.get("mislead"), "{:.2f}"),
                value_se(r.get("lost"), "{:.2f}"),
                value_se(r.get("Freq"), "{:.2f}"),
            ]
        lines.append(cells)
    return markdown_table(header, lines)


def files_markdown(found: CollectedResults) -> str:
    """A Markdown table of the JSON files read: kind, method, tracker, rows and the commands that made them."""
    rows = []
    for f in found.files:
        made = "; ".join(f"`{c}`" for c in f.commands) or "-"
        read = ", ".join(f.settings) if f.settings else (f.note or "-")
        who = method(f.method).name if f.method else "-"
        rows.append([f"`{f.name}`", f.kind, who, f.tracker or "-", read, made])
    return markdown_table(["file", "kind", "method", "tracker", "rows", "made by"], rows)


def _curriculum_section(found: CollectedResults) -> list[str]:
    text = ["## Curriculum of the pool (the paper's evolution figure)", ""]
    if not found.curricula:
        return [*text, "Not measured: run `python -m sb3_avt.evaluate_meta --parts curriculum`.", ""]
    text += [
        "For pool snapshots at increasing steps, a team of the snapshot's target and two distractors "
        "plays against each tracker: Freq (distractors in the tracker's view per step) should rise "
        "and a tracker's SR fall with the snapshot's age, while the meta tracker holds on "
        "(the paper: SR >= 0.98).",
        "",
    ]
    for cur in found.curricula:
        episodes = f", {cur.episodes} episodes per snapshot and tracker" if cur.episodes else ""
        text += [f"### `{cur.name}`{episodes}", ""]
        if cur.plot:
            text += [f"![curriculum]({cur.plot})", ""]
        text += [curriculum_markdown(cur.rows), ""]
    return text


def _is_adversarial(path: str) -> bool:
    return Path(path).parts[0].startswith("adversarial")


def _adversarial_section(found: CollectedResults) -> list[str]:
    text = ["## Adversarial testing", ""]
    plots = [p for p in found.plots if _is_adversarial(p)]
    if not plots:
        return [
            *text,
            "Not measured: no plots in `adversarial/` yet (`python -m sb3_avt.adversarial_test`).",
            "",
        ]
    text += [
        "The frozen tracker's reward while the target and distractors, initialised from the meta "
        "policies, learn to beat it (mean and standard error over seeds), as in the paper's figure.",
        "",
    ]
    for p in plots:
        text += [f"![{Path(p).parent.as_posix()}]({p})", ""]
    return text


def _videos_section(found: CollectedResults) -> list[str]:
    text = ["## Failure videos", ""]
    if not found.videos:
        return [*text, "None yet: evaluations write them with `--videos results/videos/<tracker>`.", ""]
    text += [
        "Replays of the first lost and mislead episodes of an evaluation (left: the tracker's camera; "
        "right: the room from above, target red, distractors orange, a green ring on every player the "
        "tracker sees), with the top-down plot of the whole episode, each as failure, seed and EL; "
        "*(not reproduced)*: the replay did not give the evaluated episode's return, length and outcome.",
        "",
    ]
    rows = []
    for folder, index in found.videos:
        for setting, entries in index.items():
            cells = [
                f"{e['record']['failure']} seed {e['record'].get('seed')} EL {e['record'].get('length')} "
                f"[mp4]({folder}/{e['video']}) [png]({folder}/{e['top_down']})"
                + ("" if e.get("reproduced") else " *(not reproduced)*")
                for e in entries
            ]
            rows.append([folder, setting, "; ".join(cells) or "-"])
    return [*text, markdown_table(["folder", "setting", "episodes"], rows), ""]


def _notes(found: CollectedResults) -> list[str]:
    """The folder's hand-written ``notes.md`` (where the tables stand and why), under a heading of its own."""
    path = found.root / NOTES
    if not path.is_file():
        return []
    return ["## Where the tables stand (`notes.md`, written by hand)", "", path.read_text().strip(), ""]


def _history_section(found: CollectedResults, rows: list[ShippedRow] | None) -> list[str]:
    text = [
        HISTORY,
        "",
        "Rows of no shipped method (earlier recipes and continuations of the student, the teacher "
        'under other "in view" rules, earlier teachers, pilots), SR per setting, each named with '
        "the budget its file records; the detail is in each folder's README.",
        "",
    ]
    rest = history_rows(found.measured, rows)
    if rest:
        text += [history_table(rest), ""]
    text += ["Every study folder, with its README's headline:", "", study_folders_markdown(found.root), ""]
    linked = {c.plot for c in found.curricula} | {p for p in found.plots if _is_adversarial(p)}
    other = [p for p in found.plots if p not in linked]
    if other:
        text += ["Other plots: " + ", ".join(f"[{p}]({p})" for p in other), ""]
    return text


def _files_section(found: CollectedResults) -> list[str]:
    by_folder: dict[str, list[ResultsFile]] = {}
    for f in found.files:
        by_folder.setdefault(folder_of(f.name), []).append(f)
    counts = ", ".join(f"`{folder}/` {len(fs)}" for folder, fs in sorted(by_folder.items()))
    text = [
        "## Files read",
        "",
        f"{len(found.files)} JSON files, by folder: {counts}. Every file with its kind, method, tracker, "
        f"rows and the commands that made it: [{FILES}]({FILES}).",
        "",
    ]
    if found.skipped:
        text += ["Skipped (could not be read):", ""]
        text += [f"- `{f.name}`: {f.note}" for f in found.skipped] + [""]
    return text


def report_markdown(
    found: CollectedResults,
    plot: str | None = NORMALISED_PLOT,
    shipped: list[ShippedRow] | None = None,
    sr_plot: str | None = SR_PLOT,
) -> str:
    """The README text of a results folder: the shipped methods beside the paper's tables first
    (with their budgets and the SR figure), then the folder's ``notes.md``, how each file is made,
    the curriculum, adversarial testing, failure videos, and the history of every other row.

    Args:
        found: what :func:`collect_results` read.
        plot: the normalised-reward plot's path relative to the folder (``None``: not linked).
        shipped: :func:`~sb3_avt.reporting.shipped.shipped_rows` of the folder's shipped list
            (``None``: no list; every row goes to the history).
        sr_plot: the SR-by-setting figure's path relative to the folder (``None``: not linked).
    """
    text = [
        "# Results beside the paper",
        "",
        "Written by `python -m sb3_avt.report --results "
        f"{found.root.as_posix()}` from the JSON files under this folder; do not edit by hand. First the "
        "shipped methods beside the paper, then how the files are made, then the history of every "
        "other row.",
        "",
        *headline_section(shipped, sr_plot),
        *_notes(found),
        "## How each file is made",
        "",
        markdown_table(
            ["what", "command", "writes"],
            [
                [what, f"`{cmd}`" if cmd.startswith("python") else cmd, writes]
                for what, cmd, writes in STAGE_COMMANDS
            ],
        ),
        "",
    ]
    if plot:
        text += [
            "Normalised reward against the number of distractors, every method measured "
            f"(the paper's figure): ![normalised reward]({plot})",
            "",
        ]
    text += _curriculum_section(found)
    text += _adversarial_section(found)
    text += _videos_section(found)
    text += _history_section(found, shipped)
    text += _files_section(found)
    return "\n".join(text)


def files_report(found: CollectedResults) -> str:
    """``files.md``: every JSON file read, with the commands that made it."""
    return "\n".join(
        [
            "# Files read by the report",
            "",
            f"Written by `python -m sb3_avt.report --results {found.root.as_posix()}`; do not edit by hand.",
            "",
            files_markdown(found),
            "",
        ]
    )


def write_report(
    root: str | os.PathLike, methods: Mapping[str, str] | None = None, draw_missing_curriculum: bool = True
) -> tuple[str, CollectedResults]:
    """Write ``README.md``, ``files.md``, ``normalised_reward.png`` and, with a ``shipped.yaml``,
    ``sr_by_setting.png`` into the results folder ``root``.

    Args:
        root: the results folder.
        methods: method keys for given files, as for :func:`collect_results`.
        draw_missing_curriculum: draw a curriculum file's plot beside it when it has none.

    Returns:
        The README text, and what was read.
    """
    import matplotlib.pyplot as plt

    root = Path(root)
    found = collect_results(root, methods)
    for cur in found.curricula:
        if cur.plot is None and draw_missing_curriculum and cur.rows:
            fig = plot_curriculum(cur.rows)
            target = (root / cur.name).with_suffix(".png")
            fig.savefig(target, dpi=110)
            plt.close(fig)
            cur.plot = target.relative_to(root).as_posix()
            found.plots = sorted({*found.plots, cur.plot})
    fig = plot_normalised_reward(found.measured)
    fig.savefig(root / NORMALISED_PLOT, dpi=110)
    plt.close(fig)
    entries = load_shipped(root)
    rows = None if entries is None else shipped_rows(entries, found.measured)
    if rows is not None:
        fig = plot_sr_by_setting(rows)
        fig.savefig(root / SR_PLOT, dpi=110)
        plt.close(fig)
    text = report_markdown(found, shipped=rows, sr_plot=SR_PLOT if rows is not None else None)
    write_atomic(root / README, text)
    write_atomic(root / FILES, files_report(found))
    return text, found


__all__ = [
    "FILES",
    "HISTORY",
    "NORMALISED_PLOT",
    "README",
    "STAGE_COMMANDS",
    "CollectedResults",
    "Curriculum",
    "ResultsFile",
    "ResultsFileWarning",
    "collect_results",
    "curriculum_markdown",
    "files_markdown",
    "files_report",
    "read_measured",
    "report_markdown",
    "write_report",
]
