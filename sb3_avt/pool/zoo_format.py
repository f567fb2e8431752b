"""How a pool describes a checkpoint in its manifest, and which classes it may rebuild.

The class allow-list (algorithms and policies are imported only from trusted modules or after
registration), the JSON forms of ``policy_kwargs`` (classes as import paths, tuples tagged) and of
gymnasium spaces, and the hyper-parameters and versions recorded with each entry. Split out of
:mod:`sb3_avt.pool.zoo`, which re-exports the public names.
"""

from __future__ import annotations

import contextlib
import dataclasses
import importlib
import inspect
import math
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.policies import BasePolicy

from sb3_avt.envs.single_agent import ROLES

DEFAULT_ALGORITHMS = {
    "stable_baselines3.PPO": "stable_baselines3.ppo.ppo.PPO",
    "stable_baselines3.A2C": "stable_baselines3.a2c.a2c.A2C",
    "sb3_contrib.RecurrentPPO": "sb3_contrib.ppo_recurrent.ppo_recurrent.RecurrentPPO",
}
FIRST_PARTY = "sb3_avt."  # this package's own algorithm subclasses (e.g. FastRecurrentPPO) are trusted
TRUSTED_MODULES = ("stable_baselines3.", "sb3_contrib.", "sb3_avt.", "torch.nn.", "torch.optim.")
# seed is left out: restoring it would reseed the global RNGs at every load (pass seed= to load)
_NOT_HYPERPARAMETERS = {"self", "policy", "env", "policy_kwargs", "device", "_init_setup_model", "seed"}

#: Most elements a space in a manifest may have (a 3x120x120 image has 43,200).
MAX_SPACE_ELEMENTS = 2**24
#: A description may build a policy of at most this many times the bytes its ``policy.pth`` holds
#: (plus :data:`SIZE_SLACK_BYTES`): far more means the description was edited, not saved with the file.
SIZE_RATIO = 2
SIZE_SLACK_BYTES = 2**20

_algorithms: set[str] = set(DEFAULT_ALGORITHMS.values())
_classes: set[str] = set()


class ZooError(ValueError):
    """A pool or checkpoint problem: missing or corrupt file, wrong spaces, untrusted class, empty pool."""


# ----------------------------------------------------------------------------- class allow-list
def class_path(cls: type) -> str:
    """``module.QualName`` of a class; refuses classes that cannot be imported back by that path."""
    path = f"{cls.__module__}.{cls.__qualname__}"
    if "<locals>" in path or _import(path) is not cls:
        raise ZooError(f"class {path} cannot be imported back by its path; define it at module level")
    return path


def _import(path: str) -> Any:
    parts = path.split(".")
    for i in range(len(parts) - 1, 0, -1):
        try:
            obj: Any = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        try:
            for name in parts[i:]:
                obj = getattr(obj, name)
        except AttributeError:
            return None
        return obj
    return None


def register_algorithm(algorithm: type[BaseAlgorithm] | str) -> str:
    """Allow a further algorithm class (a ``BaseAlgorithm`` subclass) in pools; returns its path."""
    cls = _import(algorithm) if isinstance(algorithm, str) else algorithm
    if not (inspect.isclass(cls) and issubclass(cls, BaseAlgorithm)):
        raise TypeError(f"register_algorithm needs a BaseAlgorithm subclass, got {algorithm!r}")
    path = class_path(cls)
    _algorithms.add(path)
    return path


def register_class(cls: type | str) -> str:
    """Allow a policy class, or a class used in ``policy_kwargs``, outside :data:`TRUSTED_MODULES`."""
    obj = _import(cls) if isinstance(cls, str) else cls
    if not inspect.isclass(obj):
        raise TypeError(f"register_class needs a class, got {cls!r}")
    path = class_path(obj)
    _classes.add(path)
    return path


def _resolve(path: Any, kind: str, where: str) -> type:
    """Import an allow-listed class; ``kind`` is ``algorithm``, ``policy`` or ``policy_kwargs``."""
    if not isinstance(path, str):
        raise ZooError(f"{where}: {kind} class path must be a string, got {path!r}")
    path = DEFAULT_ALGORITHMS.get(path, path) if kind == "algorithm" else path
    if kind == "algorithm":
        allowed = path in _algorithms or path.startswith(FIRST_PARTY)
        valid = f"{sorted(_algorithms)}, algorithms under {FIRST_PARTY!r} or given to register_algorithm"
    else:
        allowed = path in _classes or path.startswith(TRUSTED_MODULES)
        valid = f"classes under {list(TRUSTED_MODULES)} or given to register_class"
    if not allowed:
        raise ZooError(f"{where}: {kind} class {path!r} is not allow-listed; valid: {valid}")
    cls = _import(path)
    base: tuple[type, ...] = {
        "algorithm": (BaseAlgorithm,),
        "policy": (BasePolicy,),
        "policy_kwargs": (th.nn.Module, th.optim.Optimizer),
    }[kind]
    exempt = kind == "policy_kwargs" and path in _classes
    if not inspect.isclass(cls) or not (exempt or issubclass(cls, base)):
        raise ZooError(f"{where}: {kind} {path!r} does not name a subclass of {[b.__name__ for b in base]}")
    return cls


# ----------------------------------------------------------------------------- JSON forms
def _number(x: float) -> float | str:
    return float(x) if math.isfinite(x) else str(float(x))  # "inf", "-inf", "nan": strict JSON


def _jsonable(value: Any, where: str) -> Any:
    """Plain JSON for metrics and configs: tuples become lists, classes import paths."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        value = dataclasses.asdict(value)
    if isinstance(value, np.generic | np.ndarray):
        value = value.tolist()
    if value is None or isinstance(value, bool | int | str):
        return value
    if isinstance(value, float):
        return _number(value)
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, type):
        return f"{value.__module__}.{value.__qualname__}"
    if isinstance(value, list | tuple):
        return [_jsonable(v, f"{where}[{i}]") for i, v in enumerate(value)]
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v, f"{where}[{k!r}]") for k, v in value.items()}
    raise ZooError(f"{where} = {value!r} ({type(value).__name__}) cannot be written to a JSON manifest")


def encode_kwargs(value: Any, where: str = "policy_kwargs") -> Any:
    """JSON form of keyword arguments that decodes back exactly.

    Classes become ``{"__class__": path}`` (allow-listed only), tuples ``{"__tuple__": [...]}``.
    """
    if isinstance(value, np.generic):
        value = value.item()
    if value is None or isinstance(value, bool | int | str):
        return value
    if isinstance(value, float):
        return value if math.isfinite(value) else {"__float__": str(value)}
    if isinstance(value, type):
        path = class_path(value)
        _resolve(path, "policy_kwargs", where)
        return {"__class__": path}
    if isinstance(value, tuple):
        return {"__tuple__": [encode_kwargs(v, f"{where}[{i}]") for i, v in enumerate(value)]}
    if isinstance(value, list):
        return [encode_kwargs(v, f"{where}[{i}]") for i, v in enumerate(value)]
    if isinstance(value, Mapping) and all(isinstance(k, str) for k in value):
        return {k: encode_kwargs(v, f"{where}[{k!r}]") for k, v in value.items()}
    raise ZooError(
        f"{where} = {value!r} ({type(value).__name__}) cannot be stored: use JSON values, tuples, "
        "string-keyed dicts and classes"
    )


def decode_kwargs(value: Any, where: str = "policy_kwargs") -> Any:
    """Inverse of :func:`encode_kwargs`; classes are imported only if allow-listed."""
    if isinstance(value, list):
        return [decode_kwargs(v, where) for v in value]
    if not isinstance(value, dict):
        return value
    if set(value) == {"__class__"}:
        return _resolve(value["__class__"], "policy_kwargs", where)
    if set(value) == {"__tuple__"}:
        if not isinstance(value["__tuple__"], list):
            raise ZooError(f"{where}: {_short(value)} is invalid; valid: {{'__tuple__': [a list of values]}}")
        return tuple(decode_kwargs(v, where) for v in value["__tuple__"])
    if set(value) == {"__float__"}:
        if value["__float__"] not in ("inf", "-inf", "nan"):
            raise ZooError(
                f"{where}: {_short(value)} is invalid; valid: {{'__float__': 'inf', '-inf' or 'nan'}}"
            )
        return float(value["__float__"])
    return {k: decode_kwargs(v, where) for k, v in value.items()}


def _bound(a: np.ndarray) -> Any:
    """A Box bound as JSON: one number when all are equal, else nested lists; non-finite as strings."""
    a = np.asarray(a)
    value = a.flat[0].item() if a.size and np.all(a == a.flat[0]) else a.tolist()
    return _floats(value) if np.issubdtype(a.dtype, np.floating) else value


def _floats(v: Any) -> Any:
    return [_floats(x) for x in v] if isinstance(v, list) else _number(v)


def _unbound(v: Any) -> Any:
    return [_unbound(x) for x in v] if isinstance(v, list) else float(v) if isinstance(v, str) else v


def space_to_json(space: spaces.Space) -> dict[str, Any]:
    """A JSON description of a gymnasium space (Box, Discrete, MultiDiscrete, MultiBinary, Dict, Tuple)."""
    if isinstance(space, spaces.Box):
        dtype = str(space.dtype)
        return {
            "type": "Box",
            "shape": list(space.shape),
            "dtype": dtype,
            "low": _bound(space.low),
            "high": _bound(space.high),
        }
    if isinstance(space, spaces.Discrete):
        return {"type": "Discrete", "n": int(space.n), "start": int(space.start)}
    if isinstance(space, spaces.MultiDiscrete):
        return {
            "type": "MultiDiscrete",
            "nvec": space.nvec.tolist(),
            "start": space.start.tolist(),
            "dtype": str(space.dtype),
        }
    if isinstance(space, spaces.MultiBinary):
        return {"type": "MultiBinary", "n": np.asarray(space.n).tolist()}
    if isinstance(space, spaces.Dict):
        return {
            "type": "Dict",
            "keys": list(space.spaces),
            "spaces": {k: space_to_json(s) for k, s in space.spaces.items()},
        }
    if isinstance(space, spaces.Tuple):
        return {"type": "Tuple", "spaces": [space_to_json(s) for s in space.spaces]}
    raise ZooError(f"space {space} ({type(space).__name__}) cannot be described in a manifest")


def space_compatible(saved: spaces.Space, expected: spaces.Space) -> bool:
    """Whether a checkpoint of observation (or action) space ``saved`` fits ``expected``: equal, or
    of the same structure (Dict keys, Tuple length) with every Box of the same shape and dtype and
    bounds that contain the expected Box's. A network does not read a Box's bounds; a checkpoint
    saved with wider ones (the grounded state's ``-inf..inf`` before its poses were bounded) was
    trained on observations inside the narrower ones too."""
    if saved == expected:
        return True
    if isinstance(saved, spaces.Dict) and isinstance(expected, spaces.Dict):
        return list(saved.spaces) == list(expected.spaces) and all(
            space_compatible(saved[k], expected[k]) for k in saved.spaces
        )
    if isinstance(saved, spaces.Tuple) and isinstance(expected, spaces.Tuple):
        return len(saved.spaces) == len(expected.spaces) and all(
            space_compatible(a, b) for a, b in zip(saved.spaces, expected.spaces, strict=True)
        )
    if isinstance(saved, spaces.Box) and isinstance(expected, spaces.Box):
        return (
            saved.shape == expected.shape
            and saved.dtype == expected.dtype
            and bool(np.all(saved.low <= expected.low))
            and bool(np.all(saved.high >= expected.high))
        )
    return False


def space_from_json(d: Mapping[str, Any]) -> spaces.Space:
    """Inverse of :func:`space_to_json`; refuses (``ZooError``) a malformed or oversized description."""
    try:
        space = _space_from_json(d)
    except ZooError:
        raise
    except (KeyError, TypeError, ValueError, AttributeError, OverflowError, RecursionError) as e:
        raise ZooError(f"bad space description {_short(d)}: {type(e).__name__}: {e}") from None
    size = _elements(space)
    if size > MAX_SPACE_ELEMENTS:
        raise ZooError(f"space {_short(d)} has {size} elements; valid: at most {MAX_SPACE_ELEMENTS}")
    return space


def _space_from_json(d: Any) -> spaces.Space:
    if not isinstance(d, Mapping):
        raise ZooError(f"a space description must be a mapping, got {_short(d)}")
    kind = d.get("type")
    if kind == "Box":
        dtype = np.dtype(d["dtype"])
        shape = tuple(d["shape"])
        if not all(isinstance(n, int) and not isinstance(n, bool) and n >= 0 for n in shape):
            raise ZooError(f"Box shape {list(shape)} invalid; valid: a list of ints >= 0")
        if math.prod(shape) > MAX_SPACE_ELEMENTS:  # before broadcast_to allocates it
            raise ZooError(
                f"Box shape {list(shape)} has {math.prod(shape)} elements; valid: at most {MAX_SPACE_ELEMENTS}"
            )
        low, high = (
            np.broadcast_to(np.asarray(_unbound(d[k])), shape).astype(dtype) for k in ("low", "high")
        )
        return spaces.Box(low, high, shape=shape, dtype=dtype)
    if kind == "Discrete":
        return spaces.Discrete(int(d["n"]), start=int(d.get("start", 0)))
    if kind == "MultiDiscrete":
        return spaces.MultiDiscrete(d["nvec"], dtype=d.get("dtype", "int64"), start=d.get("start"))
    if kind == "MultiBinary":
        return spaces.MultiBinary(d["n"])
    if kind == "Dict":
        return spaces.Dict({k: _space_from_json(d["spaces"][k]) for k in d["keys"]})
    if kind == "Tuple":
        return spaces.Tuple([_space_from_json(s) for s in d["spaces"]])
    raise ZooError(
        f"unknown space type {kind!r} in the manifest; valid: Box, Discrete, MultiDiscrete, MultiBinary, "
        "Dict, Tuple"
    )


def _elements(space: spaces.Space) -> int:
    if isinstance(space, spaces.Dict | spaces.Tuple):
        subs = space.spaces.values() if isinstance(space, spaces.Dict) else space.spaces
        return sum(_elements(s) for s in subs)
    return int(np.prod(space.shape)) if space.shape else 1


def _short(value: Any, limit: int = 80) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _hyperparameters(model: BaseAlgorithm) -> dict[str, Any]:
    """The model's constructor arguments that JSON holds; constant schedules are stored as their value."""
    out = {}
    for name in inspect.signature(type(model).__init__).parameters:
        if name in _NOT_HYPERPARAMETERS or not (hasattr(model, name) or hasattr(model, "_" + name)):
            continue
        value = getattr(model, name) if hasattr(model, name) else getattr(model, "_" + name)
        if callable(value) and not isinstance(value, type):  # a schedule: keep it only if constant
            with contextlib.suppress(Exception):
                values = {float(value(p)) for p in (1.0, 0.5, 0.0)}
                value = values.pop() if len(values) == 1 else value
        with contextlib.suppress(ZooError):
            if not isinstance(value, type):  # classes (e.g. a rollout buffer class) are not restored
                out[name] = encode_kwargs(value, name)
    return out


def _versions() -> dict[str, str]:
    import sb3_contrib
    import stable_baselines3

    import sb3_avt

    return {
        "sb3_avt": sb3_avt.__version__,
        "stable_baselines3": stable_baselines3.__version__,
        "sb3_contrib": sb3_contrib.__version__,
        "torch": th.__version__,
    }


# ----------------------------------------------------------------------------- entries
#: Each manifest entry's fields and the JSON types they must have (``config`` may be any JSON).
ENTRY_FIELDS: dict[str, tuple[type, ...]] = {
    "role": (str,),
    "step": (int,),
    "file": (str,),
    "sha256": (str,),
    "algorithm": (str,),
    "policy": (str,),
    "policy_kwargs": (dict,),
    "algorithm_kwargs": (dict,),
    "observation_space": (dict,),
    "action_space": (dict,),
    "metrics": (dict,),
    "config": (object,),
    "created": (str,),
    "versions": (dict,),
}
#: Fields an entry may lack (pools written before they existed), with their types.
OPTIONAL_ENTRY_FIELDS: dict[str, tuple[type, ...]] = {"run": (str,), "size": (int,)}
#: Most entries of a manifest (the largest shipped pool has 41).
MAX_ENTRIES = 100_000
_SHA256 = re.compile(r"[0-9a-f]{64}")


def check_manifest(data: Any, where: str, fmt: str, version: int) -> list[dict[str, Any]]:
    """The entries of a manifest ``data`` (parsed JSON), checked field by field.

    Only the description is checked here (types, the role, the step, the hash's form, the spaces
    and their sizes), not the files: :meth:`~sb3_avt.pool.zoo.Zoo.verify` reads those.

    Raises:
        ZooError: in one line naming the entry (index, role, step, file), the field and what is valid.
    """
    if not isinstance(data, dict):
        raise ZooError(f"{where}: a manifest is a JSON object, got a {type(data).__name__}")
    got = data.get("format_version", 0)
    if (
        data.get("format") != fmt
        or isinstance(got, bool)
        or not isinstance(got, int)
        or not 0 <= got <= version
    ):
        raise ZooError(
            f"{where} is not a {fmt} manifest of version <= {version} "
            f"(format={data.get('format')!r}, version={got!r}; valid: format {fmt!r}, an int version 0..{version})"
        )
    for key in ("name", "owner"):
        if not isinstance(data.get(key, ""), str):
            raise ZooError(f"{where}: {key!r} must be a string, got {_short(data[key])}")
    entries = data.get("entries", [])
    if not isinstance(entries, list):
        raise ZooError(f"{where}: 'entries' must be a list of entries, got {_short(entries)}")
    if len(entries) > MAX_ENTRIES:
        raise ZooError(f"{where} lists {len(entries):,} entries; valid: at most {MAX_ENTRIES:,}")
    seen: dict[tuple[Any, Any], int] = {}
    for i, entry in enumerate(entries):
        check_entry(entry, f"{where}: entry {i}")
        key = (entry["role"], entry["step"])
        if key in seen:
            raise ZooError(f"{where}: entries {seen[key]} and {i} both list {key[0]!r} at step {key[1]}")
        seen[key] = i
    return entries


def check_entry(entry: Any, where: str) -> None:
    """Check one manifest entry's fields (see :func:`check_manifest`); ``where`` names it."""
    if not isinstance(entry, dict):
        raise ZooError(f"{where} must be a JSON object, got {_short(entry)}")
    name = f"{where} ({entry.get('role')!r} at step {entry.get('step')!r}, file {entry.get('file')!r})"
    missing = [k for k in ENTRY_FIELDS if k not in entry]
    if missing:
        raise ZooError(f"{name} lacks fields {missing}; an entry has {list(ENTRY_FIELDS)}")
    present = {**ENTRY_FIELDS, **{k: t for k, t in OPTIONAL_ENTRY_FIELDS.items() if k in entry}}
    for key, types in present.items():
        value = entry[key]
        if not isinstance(value, types) or (types == (int,) and isinstance(value, bool)):
            valid = " or ".join("a JSON object" if t is dict else t.__name__ for t in types)
            raise ZooError(f"{name}: {key} = {_short(value)} is invalid; valid: {valid}")
    if entry["role"] not in ROLES:
        raise ZooError(f"{name}: role {entry['role']!r} is invalid; valid: {list(ROLES)}")
    for key in ("step", "size"):
        if entry.get(key, 0) < 0:
            raise ZooError(f"{name}: {key} {entry[key]} is invalid; valid: an int >= 0")
    if not entry["file"]:
        raise ZooError(f"{name}: file is empty; valid: a path inside the pool folder")
    if not _SHA256.fullmatch(entry["sha256"]):
        raise ZooError(f"{name}: sha256 {_short(entry['sha256'])} is invalid; valid: 64 lowercase hex digits")
    for key in ("observation_space", "action_space"):
        try:
            space_from_json(entry[key])
        except ZooError as e:
            raise ZooError(f"{name}: {key}: {e}") from None


def policy_bytes(
    policy_cls: type[BasePolicy], observation_space: Any, action_space: Any, kwargs: Any
) -> int | None:
    """Bytes of the parameters and buffers ``policy_cls(...)`` would hold, counted on torch's meta
    device, where nothing is allocated; ``None`` when the class cannot be built there."""
    to = th.nn.Module.to
    th.nn.Module.to = _stay  # type: ignore[method-assign]  # SB3 moves sub-modules while building
    try:
        with th.device("meta"):
            policy = policy_cls(observation_space, action_space, lambda _: 0.0, **kwargs)
    except Exception:  # the real build reports it, with the context of its caller
        return None
    finally:
        th.nn.Module.to = to  # type: ignore[method-assign]
    tensors = [*policy.parameters(), *policy.buffers()]
    return sum(t.numel() * t.element_size() for t in tensors)


def _stay(module: th.nn.Module, *args: Any, **kwargs: Any) -> th.nn.Module:
    return module


def check_policy_size(needed: int | None, stored: int, path: Any, name: str, described_in: str) -> None:
    """Refuse a description that builds a policy far larger than the ``stored`` bytes of its ``policy.pth``.

    A manifest edited to ``lstm_hidden_size: 10**7`` would otherwise make the rebuild try to
    allocate terabytes before any tensor is read.
    """
    if needed is not None and needed > SIZE_RATIO * stored + SIZE_SLACK_BYTES:
        raise ZooError(
            f"checkpoint {path}: {described_in} describes a {name} of {needed / 2**20:,.1f} MiB of parameters, "
            f"but its policy.pth holds {stored / 2**20:,.1f} MiB; valid: the description it was saved with"
        )
    if needed is not None and stored > SIZE_RATIO * needed + SIZE_SLACK_BYTES:  # never unpack far more
        raise ZooError(
            f"checkpoint {path}: its policy.pth unpacks to {stored / 2**20:,.1f} MiB, but {described_in} "
            f"describes a {name} of {needed / 2**20:,.1f} MiB of parameters; valid: the file saved with it"
        )
