#!/usr/bin/env bash
# Builds the MuJoCo C-API anchors of `sroc bench` (mujoco_bench.cpp, anchor.hpp):
#   <dir>/mujoco_puma560, <dir>/mujoco_panda   mj_step (RK4, Euler) and mj_forward
# on the MJCF `sroc export mjcf --no-visual` writes for each robot (<dir>/mujoco_<robot>.xml).
# Installs what it needs: a Python virtual environment <dir>/mujoco-venv with PyPI's mujoco
# 4.0.0 (the wheel ships libmujoco.so and the C headers under mujoco/include), and g++
# (apt-get, when missing; needs root). Builds the sroc binary if it is missing
# (cargo build --release -p sroc-cli; SROC=<path> uses another).
# Usage: tools/anchors/mujoco.sh [dir]   (default target/anchors). MUJOCO_VENV=<venv> uses an
# existing venv with mujoco 4.0.0 instead.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/../.." && pwd)
dir=${1:-$repo/target/anchors}
mkdir -p "$dir"
dir=$(cd "$dir" && pwd)
command -v g++ >/dev/null || { apt-get update -qq && apt-get install -y -qq g++ >/dev/null; }
venv=${MUJOCO_VENV:-$dir/mujoco-venv}
purelib() { "$venv/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])'; }
if [ ! -x "$venv/bin/python" ] || [ ! -f "$(purelib)/mujoco/include/mujoco/mujoco.h" ]; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install -q --disable-pip-version-check mujoco==4.0.0
fi
mj=$(purelib)/mujoco
lib=$(cd "$mj" && ls libmujoco.so* | head -1)
[ -f "$mj/include/mujoco/mujoco.h" ] || { echo "error: no C headers in $mj/include" >&2; exit 1; }
sroc=${SROC:-$repo/target/release/sroc}
if [ ! -x "$sroc" ]; then
  (cd "$repo" && cargo build --release -p sroc-cli)
fi
for robot in puma560 panda; do
  xml="$dir/mujoco_$robot.xml"
  "$sroc" export mjcf --robot "$robot" --no-visual --timestep 2e-4 --integrator RK4 --out "$xml"
  bin="$dir/mujoco_$robot"
  if [ ! -x "$bin" ] || [ "$here/mujoco_bench.cpp" -nt "$bin" ] || [ "$here/anchor.hpp" -nt "$bin" ]; then
    echo "building $bin" >&2
    g++ -O3 -march=native -DNDEBUG -std=c++17 -DROBOT="\"$robot\"" -DMODEL_XML="\"$xml\"" \
      -I"$mj/include" -I"$here" "$here/mujoco_bench.cpp" -o "$bin.tmp" \
      "$mj/$lib" -Wl,-rpath,"$mj" >"$dir/mujoco_$robot.build.log" 2>&1 \
      || { tail -30 "$dir/mujoco_$robot.build.log" >&2; exit 1; }
    mv "$bin.tmp" "$bin"
  fi
  "$bin" --info >/dev/null
done
echo "built $dir/mujoco_puma560 $dir/mujoco_panda" >&2
