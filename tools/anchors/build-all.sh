#!/usr/bin/env bash
# Builds every anchor of `sroc bench` into target/anchors/ (or the directory given):
# Pinocchio for the PUMA 560 and the Panda (pinocchio.sh), MuJoCo's C API for both
# (mujoco.sh). Each script installs what it needs (a venv from PyPI; apt-get for Debian
# packages when missing). Optional tools: CI does not build them.
# Usage: tools/anchors/build-all.sh [dir]; then `sroc bench --robot puma560` (or panda) finds
# them and reports ratio = sroc / anchor for the matched items (BENCHMARKS.md).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
"$here/pinocchio.sh" "$@"
"$here/mujoco.sh" "$@"
