"""Load the policy of a standalone SB3 ``.zip`` from someone else, without running any of the file.

SB3's ``PPO.load`` / ``RecurrentPPO.load`` unpickle (cloudpickle) the ``:serialized:`` entries of
the archive's ``data`` JSON, so a crafted file runs code as it loads. :func:`load_untrusted_policy`
reads the archive the way a pool reads its entries (:meth:`~sb3_avt.pool.zoo.Zoo.load_policy`,
whose pieces it shares) and never decodes a ``:serialized:`` payload. Beside each payload SB3
writes a plain description (a class's module and methods, a dict's items, a space's fields and
repr), and only that is read:

- the policy class is named by its module and the methods it defines (or, when it defines none,
  found in its module, a trusted one, by its docstring and attribute names), and imported only
  from the pool's allow-list (:func:`~sb3_avt.pool.zoo.register_class`), as are classes in
  ``policy_kwargs``;
- the observation and action spaces are rebuilt from their description: ``Box`` (bounds of one
  value, or every value written out, as numpy prints them: exact for 0, 1, 255 or inf),
  ``Discrete``, ``MultiDiscrete``, ``MultiBinary``, and a ``Dict`` or ``Tuple`` of Boxes, Discretes
  and MultiBinaries. Every space of this package's envs is such a space, so a tracker saved with
  ``model.save`` loads as it is;
- ``policy.pth`` is read with ``torch.load(weights_only=True)``; nothing else in the archive is read.

A file whose policy class, ``policy_kwargs`` or spaces are described only by a pickle is refused
with one line saying so. Its spaces can be given instead (``observation_space=``, the env's, and
``action_space=``); given spaces must equal the described ones where there is a description. A
model you trust can also be loaded with SB3 in your own Python and added to a pool, whose manifest
describes it in plain JSON: ``Zoo.create("zoo/mine").add("tracker", model, step=0)``, then pass the
pool (``--zoo zoo/mine --pool-tracker latest`` to ``sb3_avt.evaluate``).

Example:
    >>> policy = load_untrusted_policy("downloads/tracker.zip")
    >>> actor = SB3Actor(policy)
"""

from __future__ import annotations

import ast
import importlib
import inspect
import json
import math
import os
import re
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces
from sb3_contrib.common.recurrent.policies import RecurrentActorCriticPolicy
from stable_baselines3.common.policies import BasePolicy

from sb3_avt.pool.files import MAX_FILE_BYTES, read_member, read_regular
from sb3_avt.pool.zoo import ZooError, _archive, rebuild_policy
from sb3_avt.pool.zoo_format import TRUSTED_MODULES, _resolve, decode_kwargs, space_from_json

#: How to load a file this module refuses, appended to its messages.
HOW_POOL = (
    "load a model you trust with SB3 in your own Python, add it to a pool (Zoo.add) and use the pool (--zoo)"
)
HOW_SPACES = (
    f"give its spaces (load_untrusted_policy(path, observation_space=..., action_space=...)), or {HOW_POOL}"
)
_MAX_DATA = 16 * 2**20  # bytes of the data JSON; SB3 writes a few kB
_MAX_ELEMENTS = 2**24  # elements of one Box; an image of this package has 43,200
_CLASS = re.compile(r"<class '([A-Za-z_][\w.]*)'>")
_METHOD = re.compile(r"<function ([A-Za-z_][\w.]*)\.\w+ at 0x[0-9a-fA-F]+>")
_DTYPE = re.compile(r"(u?int(8|16|32|64)|float(16|32|64)|bool)")


class _UndescribedError(Exception):
    """A part of ``data`` that only a pickle describes (internal: becomes a ZooError)."""


def load_untrusted_policy(
    path: str | os.PathLike,
    device: th.device | str = "cpu",
    observation_space: spaces.Space | None = None,
    action_space: spaces.Space | None = None,
) -> BasePolicy:
    """The policy of an SB3 ``model.save`` archive, for inference (eval mode), without unpickling.

    Args:
        path: an SB3 ``.zip`` (PPO, A2C, RecurrentPPO, ...) of unknown origin.
        device: where to put the networks.
        observation_space, action_space: the spaces to build the policy for (those of the env it
            will act in); needed when the file describes its spaces only by a pickle, otherwise
            checked against the file's.

    Raises:
        ZooError: (a ``ValueError``) the file is missing, not a regular file, larger than
            :data:`~sb3_avt.pool.files.MAX_FILE_BYTES` or not an SB3 archive, a member would
            unpack to far more than it packs (an archive bomb), it describes its
            policy only by a pickle, names a class outside the allow-list, its spaces differ from
            the given ones, or ``policy.pth`` holds more than tensors.
    """
    path = Path(path)
    raw, _ = read_regular(path, MAX_FILE_BYTES)
    with _archive(raw, path) as archive:
        data = _read_data(archive, path)
    policy_cls = _policy_class(data.get("policy_class"), path)
    kwargs = _policy_kwargs(data.get("policy_kwargs", {}), path)
    spaces_ = []
    for key, given in (("observation_space", observation_space), ("action_space", action_space)):
        try:
            described = space_from_json(_space_json(data.get(key)))
        except (_UndescribedError, KeyError, TypeError, ValueError) as e:
            if given is None:
                detail = f" ({e})" if str(e) else ""
                raise ZooError(
                    f"{path}: its {key} is described only by a pickle{detail}, which is never loaded; "
                    + HOW_SPACES
                ) from None
            described = None
        if described is not None and given is not None and described != given:
            raise ZooError(f"{path}: its {key} is {described}, but {given} was given")
        spaces_.append(given if given is not None else described)
    use_sde = data.get("use_sde", False)
    if not isinstance(use_sde, bool):
        raise ZooError(f"{path}: use_sde in its data must be true or false, got {use_sde!r}")
    return rebuild_policy(raw, path, policy_cls, kwargs, *spaces_, use_sde, device, "its data description")


def sb3_algorithm(policy: BasePolicy) -> str:
    """The algorithm a policy's file loads with: ``"RecurrentPPO"`` for a recurrent policy, else ``"PPO"``.

    SB3 archives do not record their algorithm; PPO and A2C share their policies.
    """
    return "RecurrentPPO" if isinstance(policy, RecurrentActorCriticPolicy) else "PPO"


def _read_data(archive: zipfile.ZipFile, path: Path) -> dict[str, Any]:
    """The archive's ``data`` as plain JSON (``:serialized:`` strings stay strings)."""
    try:
        info = archive.getinfo("data")
    except KeyError:
        raise ZooError(f"{path} has no data member; is it an SB3 model.save archive?") from None
    if info.file_size > _MAX_DATA:
        raise ZooError(f"{path}: its data member has {info.file_size} bytes, more than SB3 writes")
    raw = read_member(archive, "data", path)
    try:
        data = json.loads(raw)
    except (ValueError, RecursionError) as e:  # UnicodeDecodeError and JSONDecodeError are ValueErrors
        raise ZooError(f"{path}: its data member is not JSON: {e}") from None
    if not isinstance(data, dict):
        raise ZooError(f"{path}: its data member is not a JSON object")
    return data


def _policy_class(item: Any, path: Path) -> type[BasePolicy]:
    """The allow-listed policy class that SB3's description of it names.

    SB3 lists the class's own attributes beside the pickle: its ``__module__``, ``__doc__`` and
    methods as ``"<function QualName.method at 0x...>"``. The methods name the class; one that
    defines none (e.g. a subclass that only mixes two in) is looked up among the classes of its
    module, if that module is a trusted one, by its docstring and the names of its own attributes.
    """
    item = item if isinstance(item, dict) else {}
    module = item.get("__module__")
    names = {m.group(1) for v in item.values() if isinstance(v, str) and (m := _METHOD.fullmatch(v))}
    found = f"{module}.{names.pop()}" if isinstance(module, str) and len(names) == 1 else None
    if found is None and isinstance(module, str) and f"{module}.".startswith(TRUSTED_MODULES):
        found = _class_by_attributes(module, item)
    if found is None:
        raise ZooError(
            f"{path}: its policy class is described only by a pickle, which is never loaded; {HOW_POOL}"
        )
    return _resolve(found, "policy", str(path))


def _own_attributes(names: Any) -> set[str]:
    """Attribute names a class sets itself (dunders and the abc cache differ between Pythons)."""
    return {n for n in names if not (n.startswith("__") and n.endswith("__")) and n != "_abc_impl"}


def _class_by_attributes(module: str, item: dict[str, Any]) -> str | None:
    """The path of the one class of ``module`` with ``item``'s docstring and own attributes, if one."""
    try:
        namespace = vars(importlib.import_module(module))
    except (ImportError, ValueError):
        return None
    wanted = _own_attributes(set(item) - {":type:", ":serialized:"})
    found = {
        obj
        for obj in namespace.values()
        if inspect.isclass(obj)
        and obj.__module__ == module
        and obj.__doc__ == item.get("__doc__")
        and _own_attributes(vars(obj)) == wanted
    }
    return f"{module}.{found.pop().__qualname__}" if len(found) == 1 else None


def _policy_kwargs(item: Any, path: Path) -> dict[str, Any]:
    """``policy_kwargs`` from JSON; SB3 writes a class as ``"<class 'path'>"``, imported if allow-listed."""
    if isinstance(item, dict) and ":serialized:" in item:
        if item.get(":type:") != "<class 'dict'>":
            raise ZooError(
                f"{path}: its policy_kwargs are described only by a pickle, which is never loaded; {HOW_POOL}"
            )
        item = {k: v for k, v in item.items() if k not in (":type:", ":serialized:")}
    if item is None:
        return {}
    if not isinstance(item, dict):
        raise ZooError(f"{path}: its policy_kwargs must be a JSON object, got {item!r}")
    encoded: dict[str, Any] = {}
    for key, value in item.items():
        if isinstance(value, str) and (m := _CLASS.fullmatch(value)):
            encoded[key] = {"__class__": m.group(1)}
        elif isinstance(value, str) and "<" in value:  # the repr of a pickled object, e.g. a dict of classes
            raise ZooError(
                f"{path}: its policy_kwargs[{key!r}] = {value[:80]!r} is described only by a pickle, which "
                f"is never loaded; {HOW_POOL}"
            )
        else:
            encoded[key] = value
    return decode_kwargs(encoded, f"{path} policy_kwargs")


# ----------------------------------------------------------------------------- spaces
def _space_json(item: Any) -> dict[str, Any]:
    """The :func:`space_to_json` form of SB3's description of a space (its fields beside the pickle)."""
    if not isinstance(item, dict):
        raise _UndescribedError()
    found = _CLASS.fullmatch(str(item.get(":type:")))
    if not found or not found.group(1).startswith("gymnasium.spaces."):
        raise _UndescribedError(f"type {item.get(':type:')!r}")
    kind = found.group(1).rsplit(".", 1)[1]
    if kind == "Box":
        shape, dtype = _shape(item["_shape"]), _dtype(item["dtype"])
        low, high = _array(item["low"], shape), _array(item["high"], shape)
        return {"type": "Box", "shape": list(shape), "dtype": dtype, "low": low, "high": high}
    if kind == "Discrete":
        return {"type": "Discrete", "n": int(item["n"]), "start": int(item["start"])}
    if kind == "MultiDiscrete":
        shape = _shape(item["_shape"])
        nvec, start = _array(item["nvec"], shape, whole=True), _array(item["start"], shape, whole=True)
        return {"type": "MultiDiscrete", "nvec": nvec, "start": start, "dtype": _dtype(item["dtype"])}
    if kind == "MultiBinary":
        n = item["n"]
        if not (isinstance(n, int) or (isinstance(n, list) and all(isinstance(x, int) for x in n))):
            raise _UndescribedError(f"MultiBinary n {n!r}")
        return {"type": "MultiBinary", "n": n}
    if kind in ("Dict", "Tuple"):
        text = item["spaces"]
        if not isinstance(text, str) or len(text) > 100_000:
            raise _UndescribedError(f"{kind} spaces")
        try:  # a dict or tuple display of space reprs; parsed, never evaluated
            node = ast.parse(text, mode="eval").body
        except (SyntaxError, ValueError, RecursionError, MemoryError):
            raise _UndescribedError(f"{kind} of spaces whose reprs are not plain") from None
        if (
            kind == "Dict"
            and isinstance(node, ast.Dict)
            and all(isinstance(k, ast.Constant) for k in node.keys)
        ):
            keys = [k.value for k in node.keys]  # type: ignore[union-attr]
            if all(isinstance(k, str) for k in keys):
                return {
                    "type": "Dict",
                    "keys": keys,
                    "spaces": {k: _repr_json(v) for k, v in zip(keys, node.values, strict=True)},
                }
        if kind == "Tuple" and isinstance(node, ast.Tuple):
            return {"type": "Tuple", "spaces": [_repr_json(v) for v in node.elts]}
    raise _UndescribedError(f"space {kind}")


def _repr_json(node: ast.expr) -> dict[str, Any]:
    """The JSON form of a parsed space repr: ``Box(0.0, 1.0, (6,), float32)``, ``Discrete(7)``, ..."""
    if not (isinstance(node, ast.Call) and isinstance(node.func, ast.Name)):
        raise _UndescribedError("a space repr")
    kind, args = node.func.id, node.args
    keywords = {k.arg: _literal(k.value) for k in node.keywords}
    if kind == "Box" and len(args) == 4 and not keywords and isinstance(args[3], ast.Name):
        shape = _shape(_literal(args[2]))
        low, high = _literal(args[0]), _literal(args[1])
        if not all(isinstance(b, int | float) for b in (low, high)):
            raise _UndescribedError("Box bounds")
        return {"type": "Box", "shape": list(shape), "dtype": _dtype(args[3].id), "low": low, "high": high}
    if kind == "Discrete" and len(args) == 1 and set(keywords) <= {"start"}:
        return {"type": "Discrete", "n": _int(_literal(args[0])), "start": _int(keywords.get("start", 0))}
    if kind == "MultiBinary" and len(args) == 1 and not keywords:
        return {"type": "MultiBinary", "n": _int(_literal(args[0]))}
    if kind == "Tuple" and not keywords:
        return {"type": "Tuple", "spaces": [_repr_json(a) for a in args]}
    raise _UndescribedError(f"space repr {kind}")


def _literal(node: ast.expr) -> Any:
    """A number, ``inf``, ``nan``, or a tuple of them, from a parsed repr."""
    if (
        isinstance(node, ast.Constant)
        and isinstance(node.value, int | float)
        and not isinstance(node.value, bool)
    ):
        return node.value
    if isinstance(node, ast.Name) and node.id in ("inf", "nan"):
        return float(node.id)
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub | ast.UAdd):
        value = _literal(node.operand)
        if isinstance(value, int | float):
            return -value if isinstance(node.op, ast.USub) else value
    if isinstance(node, ast.Tuple):
        return tuple(_literal(e) for e in node.elts)
    raise _UndescribedError("a repr value")


def _int(value: Any) -> int:
    if not isinstance(value, int):
        raise _UndescribedError(f"integer {value!r}")
    return value


def _shape(value: Any) -> tuple[int, ...]:
    if not isinstance(value, list | tuple) or not all(isinstance(x, int) and x >= 0 for x in value):
        raise _UndescribedError(f"shape {value!r}")
    if math.prod(value) > _MAX_ELEMENTS:
        raise _UndescribedError(f"shape {value!r} of more than {_MAX_ELEMENTS} elements")
    return tuple(value)


def _dtype(value: Any) -> str:
    if not isinstance(value, str) or not _DTYPE.fullmatch(value):
        raise _UndescribedError(f"dtype {value!r}")
    return value


def _array(text: Any, shape: tuple[int, ...], whole: bool = False) -> Any:
    """Numbers from numpy's ``str`` of an array: one value if all are equal (unless ``whole``), else lists.

    numpy shortens big arrays with ``...``; such an array is taken as uniform when every value it
    shows is equal, else (or if ``whole``) refused.
    """
    if not isinstance(text, str):
        raise _UndescribedError(f"array {text!r}")
    tokens = text.replace("[", " ").replace("]", " ").split()
    shortened = "..." in tokens
    try:
        values = [float(t) for t in tokens if t != "..."]
    except ValueError:
        raise _UndescribedError(f"array {text[:40]!r}") from None
    if values and len(set(values)) == 1 and not whole:
        value = values[0]
        return int(value) if value.is_integer() else value
    if shortened or len(values) != math.prod(shape):
        raise _UndescribedError(f"array {text[:40]!r} of shape {shape}")
    return np.asarray(values).reshape(shape).tolist()
