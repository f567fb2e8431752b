"""Comparisons of two code paths' floating-point results that hold on any CPU (issue 37).

Two paths that compute the same thing (a fused LSTM and the stock loop, a compacted batch and the
full one) sum in another order and, on another processor, through other oneDNN / MKL kernels: each
element then differs by a few float32 ulps of the *terms* it sums, which for an element near zero
is far more than ulps of the element itself. An element-wise ``atol`` at 1e-6 sits at that noise;
a bound on the whole tensor's difference relative to its norm does not, and still catches a wrong
result (a missing term, a wrong sign, a dropped sequence), which moves the norm by far more.
"""

from __future__ import annotations

import torch as th


def assert_close_by_norm(actual: th.Tensor, expected: th.Tensor, rel: float, msg: str = "") -> None:
    """``||actual - expected|| <= rel * ||expected|| + 1e-7``: one bound for the whole tensor."""
    actual, expected = actual.detach().double(), expected.detach().double()
    assert actual.shape == expected.shape, f"{msg}: shape {tuple(actual.shape)} != {tuple(expected.shape)}"
    diff, scale = float((actual - expected).norm()), float(expected.norm())
    assert diff <= rel * scale + 1e-7, f"{msg}: |difference| {diff:.3g} > {rel:g} x |expected| {scale:.3g}"
