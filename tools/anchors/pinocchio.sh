#!/usr/bin/env bash
# Builds the Pinocchio (C++) anchors of `sroc bench` (pinocchio_bench.cpp, anchor.hpp):
#   <dir>/pinocchio_puma560   the PUMA 560 (AKB parameters), built joint by joint
#   <dir>/pinocchio_panda     robots/panda.urdf via pinocchio::urdf::buildModel, fingers locked
# Installs what it needs: a Python virtual environment <dir>/venv with PyPI's libpinocchio
# 4.1.0 (the C++ library and headers, and its cmeel dependencies) and cmeel-urdfdom-headers
# (the URDF parser's headers, which libpinocchio does not pull in), and Debian's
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
if [ ! -x "$venv/bin/python" ] || ! "$venv/bin/python" -c 'import cmeel' 2>/dev/null \
   || [ ! -f "$("$venv/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')/cmeel.prefix/include/urdfdom_headers/urdf_model/model.h" ]; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install -q --disable-pip-version-check libpinocchio==4.1.0 cmeel-urdfdom-headers==3.0.0
fi
sp=$("$venv/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')/cmeel.prefix
# -DEIGEN_MAX_ALIGN_BYTES=16: the PyPI library is built for baseline x86-64 (16-byte Eigen
# alignment); with -march=native (AVX) Eigen would align to 32 bytes and the layout of Model and
# Data would no longer match the library's (a crash when the library builds the model).
flags=(-O3 -march=native -DEIGEN_MAX_ALIGN_BYTES=16 -DNDEBUG -std=c++17 -w
  -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30
  -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_FUSION_INVOKE_MAX_ARITY=12
  -I"$sp/include" -I"$sp/include/urdfdom_headers" -I"$sp/include/urdfdom" -I/usr/include/eigen3 -I"$here")
libs=(-L"$sp/lib" -lpinocchio_parsers -lpinocchio_default -lurdfdom_model -Wl,-rpath,"$sp/lib")
build() {  # name, extra flags…
  local name=$1; shift
  local bin="$dir/$name"
  if [ ! -x "$bin" ] || [ "$here/pinocchio_bench.cpp" -nt "$bin" ] || [ "$here/anchor.hpp" -nt "$bin" ]; then
    echo "building $bin" >&2
    g++ "${flags[@]}" "$@" "$here/pinocchio_bench.cpp" -o "$bin.tmp" "${libs[@]}" >"$dir/$name.build.log" 2>&1 \
      || { tail -30 "$dir/$name.build.log" >&2; exit 1; }
    mv "$bin.tmp" "$bin"
  fi
}
build pinocchio_puma560 -DROBOT_PUMA560
# The URDF parser's code paths depend on the urdfdom headers' version: pass what the library's
# CMake target (pinocchio::pinocchio_parsers) would.
build pinocchio_panda -DROBOT_PANDA -DURDF_PATH="\"$repo/robots/panda.urdf\"" -DPINOCCHIO_WITH_URDFDOM \
  -DPINOCCHIO_URDFDOM_HEADERS_MAJOR_VERSION=3 -DPINOCCHIO_URDFDOM_HEADERS_MINOR_VERSION=0 \
  -DPINOCCHIO_URDFDOM_HEADERS_PATCH_VERSION=0
"$dir/pinocchio_puma560" --info >/dev/null
"$dir/pinocchio_panda" --info >/dev/null
echo "built $dir/pinocchio_puma560 $dir/pinocchio_panda" >&2
