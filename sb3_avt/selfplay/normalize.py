"""A running reward normaliser (one per role), that ignores padding slots and can be saved."""

from __future__ import annotations

from typing import Any

import numpy as np
from stable_baselines3.common.running_mean_std import RunningMeanStd


class ReturnNormalizer:
    """Scales rewards by the running standard deviation of the discounted return, as VecNormalize does.

    Unlike ``VecNormalize`` it takes a validity mask, so dead slots (absent distractors) neither
    update the statistics nor are rescaled, and its state is a plain dict for JSON checkpoints.

    Args:
        gamma: discount of the return whose spread is tracked.
        clip: rewards are clipped to ``[-clip, clip]`` after scaling.
        epsilon: added to the variance.
    """

    def __init__(self, gamma: float = 0.99, clip: float = 10.0, epsilon: float = 1e-8) -> None:
        if not 0.0 <= gamma < 1.0:
            raise ValueError(f"gamma={gamma!r} invalid; valid: 0 <= gamma < 1")
        self.gamma = gamma
        self.clip = clip
        self.epsilon = epsilon
        self.stats = RunningMeanStd(shape=())
        self._returns: np.ndarray | None = None

    def __call__(self, rewards: np.ndarray, dones: np.ndarray, valid: np.ndarray) -> np.ndarray:
        """Normalised rewards; ``dones`` end the tracked returns, ``valid`` marks slots that count."""
        rewards = np.asarray(rewards, dtype=np.float64)
        if self._returns is None or self._returns.shape != rewards.shape:
            self._returns = np.zeros_like(rewards)
        self._returns = self._returns * self.gamma + rewards
        if valid.any():
            self.stats.update(self._returns[valid])
        self._returns[np.asarray(dones, dtype=bool)] = 0.0
        scaled = np.clip(rewards / np.sqrt(self.stats.var + self.epsilon), -self.clip, self.clip)
        return np.where(valid, scaled, 0.0).astype(np.float32)

    def state_dict(self) -> dict[str, Any]:
        return {
            "gamma": self.gamma,
            "clip": self.clip,
            "mean": float(self.stats.mean),
            "var": float(self.stats.var),
            "count": float(self.stats.count),
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.gamma = float(state["gamma"])
        self.clip = float(state["clip"])
        self.stats.mean = np.float64(state["mean"])
        self.stats.var = np.float64(state["var"])
        self.stats.count = float(state["count"])


def restore_normalizers(gammas: dict[str, float], state: dict[str, Any]) -> dict[str, ReturnNormalizer]:
    """One normaliser per role (``role -> gamma``), with the statistics a run saved in ``state["normalizers"]``."""
    normalizers = {role: ReturnNormalizer(gamma=g) for role, g in gammas.items()}
    for role, saved in state.get("normalizers", {}).items():
        normalizers[role].load_state_dict(saved)
    return normalizers
