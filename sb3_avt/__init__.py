"""sb3_avt: distraction-robust active visual tracking on PyBullet, PettingZoo and Stable-Baselines3."""

__version__ = "0.1.0"
