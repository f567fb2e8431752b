"""The package's layers: a module imports only from its own layer or lower ones (issue 15, item 1).

The order, lowest first (the README's layout table shows it):

    common < envs < measure < policies < pool < selfplay < distill, baselines < evaluation
    < adversarial < reporting < stages < entry scripts

``pool`` is the checkpoint pool (``sb3_avt/pool/``), a layer of its own below self-play. Evaluation
measures; adversarial testing trains adversaries against trackers it measures with; reporting turns
the numbers into tables, pictures and READMEs without playing a game; a stage (``sb3_avt/stages/``)
is what one ``python -m sb3_avt.<stage>`` runs. Entry scripts (``sb3_avt/<stage>.py``) are imported by nothing but
their own ``__main__``. Imports under ``if TYPE_CHECKING:`` are annotations, not dependencies.
``KNOWN`` lists the upward imports not yet removed: the test fails on any other, and on an entry of
``KNOWN`` that is gone (so that the list only shrinks).
"""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).parents[1] / "sb3_avt"
ORDER = [
    "common",
    "envs",
    "measure",
    "policies",
    "pool",
    "selfplay",
    "distill",
    "evaluation",
    "adversarial",
    "reporting",
    "stages",
    "entry",
]
RANK = {**{name: i for i, name in enumerate(ORDER)}, "baselines": ORDER.index("distill"), "registration": 0}

#: Upward imports still to be removed: (importing module, imported module).
KNOWN: set[tuple[str, str]] = set()  # every upward import is gone (issue 15)


def layer(module: str) -> str:
    parts = module.split(".")
    if len(parts) == 1:
        return "package"
    return parts[1] if parts[1] in RANK else "entry"


def module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def imports(tree: ast.AST) -> list[str]:
    """Modules of ``sb3_avt`` imported anywhere in ``tree`` except under ``if TYPE_CHECKING:``."""
    found: list[str] = []

    def visit(node: ast.AST) -> None:
        if (
            isinstance(node, ast.If)
            and getattr(node.test, "id", getattr(node.test, "attr", "")) == "TYPE_CHECKING"
        ):
            for child in node.orelse:
                visit(child)
            return
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("sb3_avt"):
            found.append(node.module)
        elif isinstance(node, ast.Import):
            found.extend(a.name for a in node.names if a.name.startswith("sb3_avt"))
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(tree)
    return found


def upward_imports() -> set[tuple[str, str]]:
    out = set()
    for path in sorted(PACKAGE.rglob("*.py")):
        src = module_name(path)
        for dst in imports(ast.parse(path.read_text())):
            a, b = layer(src), layer(dst)
            if b == "package" or a == "package":
                continue  # the package's __init__ only registers the gymnasium ids
            entry_from_entry = a == b == "entry" and not src.endswith("__main__")
            if RANK[b] > RANK[a] or entry_from_entry:
                out.add((src, dst))
    return out


def test_no_module_imports_from_a_higher_layer():
    found = upward_imports()
    new = sorted(found - KNOWN)
    assert not new, f"imports that go up the layers ({' < '.join(ORDER)}): {new}"
    gone = sorted(KNOWN - found)
    assert not gone, f"these upward imports are gone: remove them from KNOWN: {gone}"


def test_the_layer_check_sees_an_upward_import(tmp_path):
    tree = ast.parse(
        "from sb3_avt.pool.zoo import Zoo\n"
        "if TYPE_CHECKING:\n    from sb3_avt.measure.runner import Setting\n"
        "def f():\n    import sb3_avt.distill.trainer\n"
    )
    assert imports(tree) == ["sb3_avt.pool.zoo", "sb3_avt.distill.trainer"]
    assert layer("sb3_avt.pool.zoo") == "pool" and layer("sb3_avt.evaluate") == "entry"
    assert RANK[layer("sb3_avt.selfplay.trainer")] > RANK[layer("sb3_avt.pool.zoo")]


def test_the_four_trainers_share_one_base():
    """Issue 15, item 5: one start (config, progress, log, threads, the run's state) for every trainer."""
    from sb3_avt.baselines.visual_rl import VisualRLTrainer
    from sb3_avt.common.trainer import StageTrainer
    from sb3_avt.distill.trainer import DaggerTrainer
    from sb3_avt.selfplay.trainer import AlternatingSelfPlay, TrackerFinetuner

    for trainer in (AlternatingSelfPlay, TrackerFinetuner, VisualRLTrainer, DaggerTrainer):
        assert issubclass(trainer, StageTrainer), trainer
        assert "open_run_state" not in trainer.__init__.__code__.co_names, trainer
