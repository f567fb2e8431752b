"""How a pool describes a checkpoint in its manifest, and which classes it may rebuild.

The class allow-list (algorithms and policies are imported only from trusted modules or after
registration), the JSON forms of ``policy_kwargs`` (classes as import paths, tuples tagged) and of
gymnasium spaces, and the hyper-parameters and versions recorded with each entry. Split out of
:mod:`sb3_avt.selfplay.zoo`, which re-exports the public names.
"""

from __future__ import annotations

import contextlib
import dataclasses
import importlib
import inspect
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.policies import BasePolicy

DEFAULT_ALGORITHMS = {
    "stable_baselines3.PPO": "stable_baselines3.ppo.ppo.PPO",
    "stable_baselines3.A2C": "stable_baselines3.a2c.a2c.A2C",
    "sb3_contrib.RecurrentPPO": "sb3_contrib.ppo_recurrent.ppo_recurrent.RecurrentPPO",
}
FIRST_PARTY = "sb3_avt."  # this package's own algorithm subclasses (e.g. FastRecurrentPPO) are trusted
TRUSTED_MODULES = ("stable_baselines3.", "sb3_contrib.", "sb3_avt.", "torch.nn.", "torch.optim.")
# seed is left out: restoring it would reseed the global RNGs at every load (pass seed= to load)
_NOT_HYPERPARAMETERS = {"self", "policy", "env", "policy_kwargs", "device", "_init_setup_model", "seed"}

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
        return tuple(decode_kwargs(v, where) for v in value["__tuple__"])
    if set(value) == {"__float__"}:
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


def space_from_json(d: Mapping[str, Any]) -> spaces.Space:
    """Inverse of :func:`space_to_json`."""
    kind = d.get("type")
    if kind == "Box":
        dtype = np.dtype(d["dtype"])
        shape = tuple(d["shape"])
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
        return spaces.Dict({k: space_from_json(d["spaces"][k]) for k in d["keys"]})
    if kind == "Tuple":
        return spaces.Tuple([space_from_json(s) for s in d["spaces"]])
    raise ZooError(
        f"unknown space type {kind!r} in the manifest; valid: Box, Discrete, MultiDiscrete, MultiBinary, "
        "Dict, Tuple"
    )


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
