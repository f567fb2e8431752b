#!/usr/bin/env bash
# The test suite: set up, lint, then run every test (pass extra pytest arguments through).
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
ruff check sb3_avt tests benchmarks
python -m pytest -q "$@"
