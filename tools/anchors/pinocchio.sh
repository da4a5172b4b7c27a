#!/usr/bin/env bash
# Builds the Pinocchio (C++) anchors of `sroc bench` (pinocchio_bench.cpp, anchor.hpp):
#   <dir>/pinocchio_puma560   the PUMA 560 (AKB parameters), built joint by joint
#   <dir>/pinocchio_panda     robots/panda.urdf via pinocchio::urdf::buildModel, fingers locked
# Installs what it needs: a Python virtual environment <dir>/venv with PyPI's pin 4.1.0 (the
# Python bindings, for the Panda's URDF import: pinocchio_urdf_model.py, and libpinocchio
# 4.1.0, the C++ library and headers the anchors link), and Debian's
# libeigen3-dev and g++ (apt-get, when missing; needs root).
# Usage: tools/anchors/pinocchio.sh [dir]   (default target/anchors; the first build takes a few
# minutes on 2 cores). PINOCCHIO_VENV=<venv> uses an existing venv with libpinocchio instead.
# Then: `sroc bench` finds the anchors under target/anchors/ (or pass --anchor <dir>/...).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/../.." && pwd)
dir=${1:-$repo/target/anchors}
mkdir -p "$dir"
dir=$(cd "$dir" && pwd)
apt_need=()
[ -d /usr/include/eigen3 ] || apt_need+=(libeigen3-dev)
command -v g++ >/dev/null || apt_need+=(g++)
if [ ${#apt_need[@]} -gt 0 ]; then
  apt-get update -qq && apt-get install -y -qq "${apt_need[@]}" >/dev/null
fi
venv=${PINOCCHIO_VENV:-$dir/venv}
if [ ! -x "$venv/bin/python" ] || ! "$venv/bin/python" -c 'import pinocchio' 2>/dev/null; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install -q --disable-pip-version-check pin==4.1.0
fi
sp=$("$venv/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')/cmeel.prefix
# -DEIGEN_MAX_ALIGN_BYTES=16: the PyPI library is built for baseline x86-64 (16-byte Eigen
# alignment); with -march=native (AVX) Eigen would align fixed-size types to 32 bytes, and
# types shared with the library must keep its layout.
flags=(-O3 -march=native -DEIGEN_MAX_ALIGN_BYTES=16 -DNDEBUG -std=c++17 -w
  -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30
  -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_FUSION_INVOKE_MAX_ARITY=12
  -I"$sp/include" -I/usr/include/eigen3 -I"$here")
libs=(-L"$sp/lib" -lpinocchio_default -Wl,-rpath,"$sp/lib")
build() {  # name, extra flags…
  local name=$1; shift
  local bin="$dir/$name"
  if [ ! -x "$bin" ] || [ "$here/pinocchio_bench.cpp" -nt "$bin" ] || [ "$here/anchor.hpp" -nt "$bin" ] \
     || [ "$dir/pinocchio_panda_model.hpp" -nt "$bin" ]; then
    echo "building $bin" >&2
    g++ "${flags[@]}" "$@" "$here/pinocchio_bench.cpp" -o "$bin.tmp" "${libs[@]}" >"$dir/$name.build.log" 2>&1 \
      || { tail -30 "$dir/$name.build.log" >&2; exit 1; }
    mv "$bin.tmp" "$bin"
  fi
}
# The Panda: Pinocchio's URDF import (Python bindings, same library) written out as C++.
model="$dir/pinocchio_panda_model.hpp"
"$venv/bin/python" "$here/pinocchio_urdf_model.py" "$repo/robots/panda.urdf" > "$model.tmp"
if cmp -s "$model.tmp" "$model"; then rm "$model.tmp"; else mv "$model.tmp" "$model"; fi
build pinocchio_puma560 -DROBOT_PUMA560
build pinocchio_panda -DROBOT_PANDA -DPANDA_MODEL="\"$model\""
"$dir/pinocchio_puma560" --info >/dev/null
"$dir/pinocchio_panda" --info >/dev/null
echo "built $dir/pinocchio_puma560 $dir/pinocchio_panda" >&2
