#!/usr/bin/env bash
# The main job: set up, then run a demo episode in the training room (Nav-2; --augment for random
# textures and light), writing a first-person video, a top-down plot and the metrics line into
# outputs/demo/.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
python -m sb3_avt.demo --out outputs/demo "$@"
