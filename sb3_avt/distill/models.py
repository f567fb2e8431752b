"""The teacher and the student of the distillation stage, and the checks made before any sampling.

- Teacher: the pool's fine-tuned meta tracker (a sb3_contrib recurrent policy on the grounded state),
  loaded parameters-only from the zoo.
- Student: :class:`~sb3_avt.policies.visual.VisualTrackerPolicy` on the ``observation="both"``
  space (it reads the ``"image"`` key only), held by a ``RecurrentPPO`` shell so the zoo can save and
  load it like every other checkpoint. The shell is built without an env and with a 2-step rollout
  buffer: DAgger never calls ``learn``, only the policy and its Adam optimizer are used.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces
from sb3_contrib import RecurrentPPO
from sb3_contrib.common.recurrent.policies import RecurrentActorCriticPolicy

from sb3_avt.distill.config import DistillConfig
from sb3_avt.envs.constants import NUM_ACTIONS
from sb3_avt.envs.observations import TrackerView, both_space, state_space
from sb3_avt.policies.visual import VisualTrackerPolicy
from sb3_avt.pool.zoo import Entry, Zoo, ZooError

ACTION_SPACE = spaces.Discrete(NUM_ACTIONS)
#: The grounded-state keys the teacher reads (the tracker's observation minus the image).
STATE_KEYS = tuple(state_space().spaces)


def resolve_device(device: str) -> th.device:
    """``"auto"``: CUDA when available, else the CPU."""
    if device == "auto":
        return th.device("cuda" if th.cuda.is_available() else "cpu")
    if device == "cuda" and not th.cuda.is_available():
        raise ValueError("device 'cuda' asked for, but torch sees no CUDA device; use 'cpu' or 'auto'")
    return th.device(device)


def student_policy_kwargs(config: DistillConfig) -> dict[str, Any]:
    """``policy_kwargs`` of the student (critic detached: DAgger trains the actor only)."""
    return {
        "attention": config.student.attention,
        **config.student.policy_kwargs(),
        "detach_critic": True,
        "optimizer_kwargs": {"eps": config.learner.adam_eps},
    }


def make_student(
    config: DistillConfig, device: th.device | str = "cpu", seed: int | None = None
) -> RecurrentPPO:
    """A fresh student: a ``RecurrentPPO`` shell around a :class:`VisualTrackerPolicy`.

    Raises:
        ValueError: an image size the network cannot take (see ``VALID_IMAGE_SIZES``).
    """
    model = RecurrentPPO(
        VisualTrackerPolicy,
        None,  # type: ignore[arg-type]
        learning_rate=config.learner.learning_rate,
        n_steps=2,
        batch_size=2,
        policy_kwargs=student_policy_kwargs(config),
        device=device,
        seed=config.seed if seed is None else seed,
        _init_setup_model=False,
    )
    model.observation_space = both_space(config.game.image_size)
    model.action_space = ACTION_SPACE
    model.n_envs = 1
    model._setup_model()
    set_learning_rate(model.policy, config.learner.learning_rate)
    return model


def init_from_student(model: RecurrentPPO, zoo: Zoo, step: int) -> Entry:
    """Copy the parameters of the student at pool ``step`` of ``zoo`` into ``model``'s policy (the
    optimizer's state is not copied); returns its entry.

    Raises:
        ZooError: no tracker at ``step``, or it is not a distilled student.
        ValueError: its network has another shape than ``model``'s (the parameter that differs is named).
    """
    entry = zoo.get("tracker", step)
    if not entry.metrics.get("student"):
        raise ZooError(
            f"init_student={step}: pool {zoo.root}'s tracker at step {step} is not a distilled student; "
            f"valid: {[e.step for e in zoo.entries('tracker') if e.metrics.get('student')]}"
        )
    source = zoo.load_policy(entry, device=model.device).state_dict()
    target = model.policy.state_dict()
    for name, value in target.items():
        if name not in source or source[name].shape != value.shape:
            found = tuple(source[name].shape) if name in source else "missing"
            raise ValueError(
                f"init_student={step}: parameter {name} is {found} there and {tuple(value.shape)} in this "
                "config's student; valid: a student of the same student.* settings"
            )
    model.policy.load_state_dict(source, strict=True)
    return entry


def make_student_policy(config: DistillConfig, device: th.device | str = "cpu") -> VisualTrackerPolicy:
    """A bare student policy (the samplers' copy; parameters come from the learner)."""
    policy = VisualTrackerPolicy(
        both_space(config.game.image_size), ACTION_SPACE, lambda _: 0.0, **student_policy_kwargs(config)
    )
    return policy.to(device)


def set_learning_rate(policy: VisualTrackerPolicy, learning_rate: float) -> None:
    for group in policy.optimizer.param_groups:
        group["lr"] = learning_rate


def teacher_entry(zoo: Zoo, step: int | None = None) -> Entry:
    """The teacher's pool entry: the tracker at ``step``, else the fine-tuned meta tracker, else the
    latest tracker snapshot; distilled students (``metrics["student"]``) are never teachers."""
    if step is not None:
        return zoo.get("tracker", step)
    trackers = [e for e in zoo.entries("tracker") if not e.metrics.get("student")]
    if not trackers:
        raise ZooError(
            f"pool {zoo.root} has no meta tracker to teach the student: run python -m sb3_avt.train_meta "
            "and python -m sb3_avt.finetune_tracker first (or set zoo= to their pool)"
        )
    tuned = [e for e in trackers if e.metrics.get("meta_tracker")]
    return (tuned or trackers)[-1]


def load_teacher(zoo: Zoo, entry: Entry, device: th.device | str = "cpu") -> RecurrentActorCriticPolicy:
    """The teacher policy of ``entry``, checked to be recurrent and to read the grounded state.

    Raises:
        ZooError: its observation space is not the grounded state's or its action space not Discrete(7).
        ValueError: it is not a recurrent (LSTM) policy.
    """
    try:
        # a meta tracker trained with range readings or its motion (issue 14) reads them; its games
        # give them
        space = zoo.spaces(entry)[0]
        policy = zoo.load_policy(
            entry,
            device=device,
            expect_observation_space=TrackerView.of(space).state_space(),
            expect_action_space=ACTION_SPACE,
        )
    except ZooError as e:
        raise ZooError(
            f"the teacher must be a meta tracker reading the grounded state (keys {list(STATE_KEYS)}) with "
            f"Discrete({NUM_ACTIONS}) actions: {e}"
        ) from e
    if not isinstance(policy, RecurrentActorCriticPolicy):
        raise ValueError(
            f"the teacher {entry.file} is a {type(policy).__name__}; a recurrent meta tracker "
            "(sb3_contrib RecurrentActorCriticPolicy) is needed"
        )
    return policy


def check_pool(zoo: Zoo, config: DistillConfig) -> None:
    """Refuse a pool without the opponents the games need, or whose opponents read another space.

    Raises:
        ZooError: no target (or no distractor while distractors play), or a snapshot of other spaces.
    """
    env = config.game.env_config()
    roles = ["target"] + (["distractor"] if env.distractor_range[1] > 0 else [])
    for role in (r for r in roles if r not in env.scripted):
        entries = zoo.entries(role)
        if not entries:
            raise ZooError(
                f"pool {zoo.root} has no {role!r} snapshot: the student's games draw target and distractors "
                "from the pool; run python -m sb3_avt.train_meta first (or set zoo= to its pool)"
            )
        zoo.load_policy(entries[-1], expect_observation_space=state_space(), expect_action_space=ACTION_SPACE)


def state_dict_to_numpy(policy: th.nn.Module) -> dict[str, np.ndarray]:
    """The parameters as CPU numpy arrays (picklable by value, for sampler processes)."""
    return {k: v.detach().cpu().numpy() for k, v in policy.state_dict().items()}


def load_numpy_state_dict(policy: th.nn.Module, state: dict[str, np.ndarray]) -> None:
    policy.load_state_dict({k: th.as_tensor(v) for k, v in state.items()}, strict=True)
