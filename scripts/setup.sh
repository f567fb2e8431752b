#!/usr/bin/env bash
# Set-up for a fresh clone: a virtual environment in .venv with sb3_avt and its dependencies.
# Sourced by scripts/demo.sh and scripts/test.sh; safe to run again (it only reinstalls when
# pyproject.toml changed). CPU by default: torch is installed first as the CPU build
# (SB3_AVT_TORCH, default "torch==2.13.0"), so the package's looser torch range is already met and
# pip pulls no multi-GB CUDA build. A GPU user installs the CUDA build of torch into .venv first
# (see README, "GPU"); the set-up then keeps whatever torch is there.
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
    .venv/bin/python -m pip install -q "${SB3_AVT_TORCH:-torch==2.13.0}"
  fi
  .venv/bin/python -m pip install -q -e ".[dev]"
  touch "$stamp"
fi
export PATH="$root/.venv/bin:$PATH"
