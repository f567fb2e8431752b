"""sb3_avt: distraction-robust active visual tracking on PyBullet, PettingZoo and Stable-Baselines3."""

__version__ = "0.1.0"

from sb3_avt.registration import register_envs as _register_envs

_register_envs()  # gymnasium ids: gymnasium.make("sb3_avt/Nav-2-v0"), see sb3_avt.envs.registration
