"""Typed configs from YAML presets with ``key.sub=value`` overrides, and run folders that keep them.

A config is a tree of frozen dataclasses. :func:`build` turns a nested dict (from
``yaml.safe_load``) into it, rejecting unknown keys with the list of valid ones;
:func:`apply_overrides` edits the dict first, so a bad override fails the same way. Run folders
save the resolved config, the command, the git revision and the seed (STYLE 4).
"""

from __future__ import annotations

import dataclasses
import json
import os
import shlex
import subprocess
import sys
import tempfile
import types
import typing
from collections.abc import Callable, Mapping, Sequence
from importlib import resources
from pathlib import Path
from typing import Any, TypeVar

import yaml

from sb3_avt.common.machine import cpu_info

T = TypeVar("T")


def _convert(tp: Any, value: Any, where: str) -> Any:
    origin = typing.get_origin(tp)
    if dataclasses.is_dataclass(tp):
        if not isinstance(value, Mapping):
            raise ValueError(f"{where}: expected a mapping, got {value!r}")
        return build(tp, value, where)
    if origin in (typing.Union, types.UnionType):
        args = typing.get_args(tp)
        if value is None and type(None) in args:
            return None
        errors = []
        for arg in args:
            if arg is type(None):
                continue
            try:
                return _convert(arg, value, where)
            except (TypeError, ValueError) as e:
                errors.append(str(e))
        raise ValueError(f"{where}: {value!r} fits none of {tp}")
    if origin is tuple:
        args = typing.get_args(tp)
        if not isinstance(value, Sequence) or isinstance(value, str):
            raise ValueError(f"{where}: expected a list, got {value!r}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_convert(args[0], v, f"{where}[{k}]") for k, v in enumerate(value))
        if len(args) != len(value):
            raise ValueError(f"{where}: expected {len(args)} items, got {value!r}")
        return tuple(
            _convert(a, v, f"{where}[{k}]") for k, (a, v) in enumerate(zip(args, value, strict=True))
        )
    if origin is dict:
        if not isinstance(value, Mapping):
            raise ValueError(f"{where}: expected a mapping, got {value!r}")
        return dict(value)
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ValueError(f"{where}: expected a number, got {value!r}")
        return float(value)
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ValueError(f"{where}: expected an int, got {value!r}")
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise ValueError(f"{where}: expected true or false, got {value!r}")
        return value
    if tp is str:
        if not isinstance(value, str):
            raise ValueError(f"{where}: expected a string, got {value!r}")
        return value
    return value


def build(cls: type[T], data: Mapping[str, Any], where: str = "config") -> T:
    """The dataclass ``cls`` from a nested mapping; unknown keys raise ``ValueError`` listing valid ones."""
    hints = typing.get_type_hints(cls)
    names = [f.name for f in dataclasses.fields(cls)]
    unknown = sorted(set(data) - set(names))
    if unknown:
        raise ValueError(f"{where}: unknown keys {unknown}; valid: {names}")
    kwargs = {k: _convert(hints[k], v, f"{where}.{k}") for k, v in data.items()}
    return cls(**kwargs)


def to_dict(config: Any) -> dict[str, Any]:
    """A plain nested dict of a config (tuples as lists), for YAML and JSON."""

    def plain(v: Any) -> Any:
        if dataclasses.is_dataclass(v):
            return {f.name: plain(getattr(v, f.name)) for f in dataclasses.fields(v)}
        if isinstance(v, tuple | list):
            return [plain(x) for x in v]
        if isinstance(v, dict):
            return {k: plain(x) for k, x in v.items()}
        return v

    return plain(config)


def apply_overrides(data: dict[str, Any], overrides: Sequence[str]) -> dict[str, Any]:
    """Apply ``a.b=value`` overrides (values parsed as YAML) to a nested dict, in place."""
    for item in overrides:
        if "=" not in item:
            raise ValueError(f"override {item!r} must look like key.sub=value")
        key, raw = item.split("=", 1)
        node = data
        parts = key.split(".")
        for p in parts[:-1]:
            if not isinstance(node.get(p), dict):
                raise ValueError(f"override {item!r}: {p!r} is not a section; sections: {sorted(node)}")
            node = node[p]
        if parts[-1] not in node:
            raise ValueError(f"override {item!r}: unknown key {parts[-1]!r}; valid: {sorted(node)}")
        node[parts[-1]] = yaml.safe_load(raw)
    return data


def load_preset(package: str, stage: str, preset: str) -> dict[str, Any]:
    """The YAML preset ``<stage>_<preset>.yaml`` shipped in ``package``, or a path to a YAML file."""
    if preset.endswith((".yaml", ".yml")):
        path = Path(preset)
        if not path.is_file():
            raise ValueError(f"config file {preset!r} not found")
        return yaml.safe_load(path.read_text()) or {}
    folder = resources.files(package)
    valid = sorted(p.name[len(stage) + 1 : -5] for p in folder.iterdir() if p.name.startswith(f"{stage}_"))
    name = f"{stage}_{preset}.yaml"
    if not (folder / name).is_file():
        raise ValueError(f"unknown preset {preset!r} for {stage}; valid: {valid} or a path to a .yaml file")
    return yaml.safe_load((folder / name).read_text()) or {}


def write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temp file and ``os.replace``."""
    write_file_atomic(path, lambda tmp: Path(tmp).write_text(text))


def write_file_atomic(path: Path, write: Callable[[str], Any]) -> None:
    """Let ``write(tmp_path)`` fill a temp file beside ``path`` (same suffix, so writers that pick
    a format from it work), then move it into place; on failure nothing is left behind."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=path.suffix)
    os.close(fd)
    try:
        write(tmp)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def git_revision() -> str:
    """The current git commit (with ``-dirty`` when the tree has changes), or ``"unknown"``."""
    root = Path(__file__).resolve().parents[2]
    try:
        rev = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True, check=True
        )
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=root,
            capture_output=True,
            text=True,
            check=True,
        )
        return rev.stdout.strip() + ("-dirty" if dirty.stdout.strip() else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def save_run_info(run_dir: Path, config: Any, seed: int, argv: Sequence[str] | None = None) -> None:
    """Keep the resolved config, the command, the git revision, the processor and the seed in ``run_dir``."""
    run_dir.mkdir(parents=True, exist_ok=True)
    write_atomic(run_dir / "config.yaml", yaml.safe_dump(to_dict(config), sort_keys=False))
    info = {
        "command": shlex.join(argv if argv is not None else sys.orig_argv),
        "git_revision": git_revision(),
        "cpu": cpu_info(),  # timings and seeded runs compare only on the same processor
        "seed": seed,
    }
    write_atomic(run_dir / "run.json", json.dumps(info, indent=2) + "\n")


def resume_config(
    run_dir: Path,
    config: Any,
    budget_keys: Sequence[str] = (),
    ignored: Sequence[str] = (),
    argv: Sequence[str] | None = None,
) -> dict[str, tuple[Any, Any]]:
    """Check a resumed run's ``config`` against its saved ``config.yaml``; record the resume.

    A resume continues the run that was configured: any changed key is refused, except the budget
    keys in ``budget_keys`` (dotted, e.g. ``"selfplay.total_interactions"``), which may grow, the
    keys or sections in ``ignored``, which this stage does not use, and keys the saved config lacks
    (added to the config class since the run began) whose value is the class's default. Accepted budget changes are
    written to ``config.yaml``; every resume is appended to ``run.json``'s ``"resumes"`` (command,
    git revision, processor and the budget changes). Returns the budget changes, ``{key: (old, new)}``.

    Raises:
        ValueError: in one line, listing every refused change as ``key old -> new``, or when the
            saved config is missing or unreadable.
    """
    path = Path(run_dir) / "config.yaml"
    try:
        saved = yaml.safe_load(path.read_text())
    except FileNotFoundError:
        raise ValueError(
            f"--resume: {path} is missing, so the resumed config cannot be checked; start a new run_dir"
        ) from None
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as e:
        raise ValueError(f"--resume: {path} is unreadable ({' '.join(str(e).split())})") from None
    if not isinstance(saved, dict):
        raise ValueError(f"--resume: {path} must hold a mapping, got {type(saved).__name__}")
    changed = config_changes(saved, config, ignored)
    budget = {
        k: (old, value) for k, (old, value) in changed.items() if k in budget_keys and _grows(old, value)
    }
    refused = {k: v for k, v in changed.items() if k not in budget}
    if refused:
        listed = ", ".join(f"{k} {old!r} -> {value!r}" for k, (old, value) in refused.items())
        allowed = f"only {list(budget_keys)} may grow" if budget_keys else "no key may change"
        raise ValueError(
            f"--resume: the config differs from the run's {path}: {listed}; a resumed run keeps its "
            f"config ({allowed}): undo the change or start a new run_dir"
        )
    if budget:
        write_atomic(path, yaml.safe_dump(to_dict(config), sort_keys=False))
    info_path = Path(run_dir) / "run.json"
    try:
        info = json.loads(info_path.read_text())
    except (OSError, ValueError):
        info = {}
    info = info if isinstance(info, dict) else {}
    resumes = info.get("resumes") if isinstance(info.get("resumes"), list) else []
    info["resumes"] = [
        *resumes,
        {
            "command": shlex.join(argv if argv is not None else sys.orig_argv),
            "git_revision": git_revision(),
            "cpu": cpu_info(),  # a resumed run may continue on another processor
            "budget": {k: list(v) for k, v in budget.items()},
        },
    ]
    write_atomic(info_path, json.dumps(info, indent=2) + "\n")
    return budget


def config_changes(saved: Any, config: Any, ignored: Sequence[str] = ()) -> dict[str, tuple[Any, Any]]:
    """How ``config`` differs from a ``saved`` config dict, ``{dotted key: (old, new)}``.

    Keys under ``ignored`` (dotted keys or sections) do not count, nor do keys the saved config
    lacks (added to the config class since it was saved) whose value in ``config`` is the class's
    default: the saved run ran with that behaviour, so it is no change.
    """
    defaults = _defaults(config)
    return {
        k: v
        for k, v in _changes(saved, to_dict(config)).items()
        if not _under(k, ignored) and not _added_at_default(saved, defaults, k, v[1])
    }


def _changes(old: Any, new: Any, prefix: str = "") -> dict[str, tuple[Any, Any]]:
    """Dotted keys whose values differ between two nested dicts (``None`` stands for a missing key)."""
    if not (isinstance(old, dict) and isinstance(new, dict)):
        return {} if old == new else {prefix: (old, new)}
    out: dict[str, tuple[Any, Any]] = {}
    for key in [*old, *(k for k in new if k not in old)]:
        out.update(_changes(old.get(key), new.get(key), f"{prefix}.{key}" if prefix else str(key)))
    return out


_MISSING = object()


def _at(tree: Any, key: str) -> Any:
    """The value at dotted ``key`` of nested dicts, or ``_MISSING``."""
    for part in key.split("."):
        if not isinstance(tree, dict) or part not in tree:
            return _MISSING
        tree = tree[part]
    return tree


def _defaults(config: Any) -> dict[str, Any]:
    """The config class's defaults as a nested dict (empty when the class has required fields)."""
    try:
        return to_dict(type(config)())
    except (TypeError, ValueError):
        return {}


def _added_at_default(saved: Any, defaults: dict[str, Any], key: str, value: Any) -> bool:
    """Whether ``key`` is absent from the saved config (added to the config class since the run
    began) and ``value`` is its default: the run ran with that behaviour, so it is no change."""
    return _at(saved, key) is _MISSING and _at(defaults, key) is not _MISSING and _at(defaults, key) == value


def _under(key: str, sections: Sequence[str]) -> bool:
    return any(key == s or key.startswith(f"{s}.") for s in sections)


def _grows(old: Any, new: Any) -> bool:
    numbers = all(isinstance(v, int | float) and not isinstance(v, bool) for v in (old, new))
    return numbers and new > old
