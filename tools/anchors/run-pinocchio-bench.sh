#!/usr/bin/env bash
# Builds and runs the Pinocchio (C++) anchor benchmark for the PUMA 560 (AKB parameters):
# RNEA, CRBA, ABA, nonlinear effects, Jacobian, and a plain operational-space tick built from
# Pinocchio + Eigen. Prints one "name  time ns" row per operation.
# Run it right beside `sroc bench` on the same machine and compare ratios, not absolute times.
# Installs what it needs: a Python virtual environment with PyPI's libpinocchio 4.1.0 (the C++
# library and headers) and cmeel-boost, and Debian's libeigen3-dev (apt-get, when missing).
# Usage: tools/anchors/run-pinocchio-bench.sh [build-dir]   (default target/anchors; the first
# build takes a few minutes on 2 cores)
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
dir=${1:-$here/../../target/anchors}
mkdir -p "$dir"
if [ ! -x "$dir/venv/bin/python" ]; then
  python3 -m venv "$dir/venv"
  "$dir/venv/bin/pip" install -q libpinocchio==4.1.0 cmeel-boost
fi
[ -d /usr/include/eigen3 ] || { apt-get update -qq && apt-get install -y -qq libeigen3-dev >/dev/null; }
sp=$("$dir/venv/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')/cmeel.prefix
bin="$dir/pinocchio_puma560"
if [ ! -x "$bin" ] || [ "$here/pinocchio_puma560.cpp" -nt "$bin" ]; then
  g++ -O3 -march=native -DNDEBUG -std=c++17 -w \
    -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 \
    -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_FUSION_INVOKE_MAX_ARITY=12 \
    -I"$sp/include" -I/usr/include/eigen3 "$here/pinocchio_puma560.cpp" -o "$bin" \
    -L"$sp/lib" -lpinocchio_default -Wl,-rpath,"$sp/lib" >"$dir/build.log" 2>&1 \
    || { tail -20 "$dir/build.log" >&2; exit 1; }
fi
"$bin"
