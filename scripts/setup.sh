#!/usr/bin/env bash
# Set-up for a fresh clone: a virtual environment in .venv with sb3_avt and its dependencies.
# Sourced by scripts/demo.sh and scripts/test.sh; safe to run again (it only reinstalls when
# pyproject.toml changed). torch is installed first (SB3_AVT_TORCH, default "torch==2.13.0"), so
# the package's looser torch range is already met: without an NVIDIA driver (no nvidia-smi) from
# PyTorch's CPU wheel index (SB3_AVT_TORCH_INDEX, default https://download.pytorch.org/whl/cpu),
# falling back to pip's own configuration where that index cannot be reached (on the development
# machine that configuration holds the CPU build; on an ordinary machine it is PyPI, whose torch
# is the multi-GB CUDA build); with a driver, from PyPI (the CUDA build). A torch already in .venv
# is kept (see README, "GPU").
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
python_bin="${PYTHON:-python3}"
if [ ! -x .venv/bin/python ]; then
  echo "[setup] creating .venv with $("$python_bin" --version)"
  "$python_bin" -m venv .venv
fi
stamp=.venv/.sb3_avt-installed
if [ ! -f "$stamp" ] || [ pyproject.toml -nt "$stamp" ]; then
  echo "[setup] installing sb3_avt and its dependencies into .venv (about a minute)"
  .venv/bin/python -m pip install -q --upgrade pip
  if ! .venv/bin/python -c "import torch" 2>/dev/null; then
    torch_req="${SB3_AVT_TORCH:-torch==2.13.0}"
    if command -v nvidia-smi >/dev/null 2>&1 && [ -z "${SB3_AVT_TORCH_INDEX:-}" ]; then
      .venv/bin/python -m pip install -q "$torch_req"
    else
      index="${SB3_AVT_TORCH_INDEX:-https://download.pytorch.org/whl/cpu}"
      .venv/bin/python -m pip install -q --timeout 10 --retries 0 --index-url "$index" "$torch_req" \
        || .venv/bin/python -m pip install -q "$torch_req"
    fi
  fi
  .venv/bin/python -m pip install -q -e ".[dev,ray]"
  touch "$stamp"
fi
export PATH="$root/.venv/bin:$PATH"
