#!/usr/bin/env bash
# One benchmark session for BENCHMARKS.md: machine facts, then `sroc bench --callgrind --json`
# for the PUMA and the Panda (every anchor built under target/anchors/ run before each round
# and after the last), the kernels at 2, 3, 6 and 7 joints, and Markdown tables of it all
# (tools/bench/summarize.py). Writes target/bench/<date>/ (JSON per run, session.md).
# Usage: tools/bench/session.sh [--core N] [extra sroc bench options…]
#   (build first: cargo build --release -p sroc-cli; tools/anchors/build-all.sh)
set -euo pipefail
cd "$(dirname "$0")/../.."
sroc=${SROC:-target/release/sroc}
[ -x "$sroc" ] || { echo "error: $sroc missing: cargo build --release -p sroc-cli" >&2; exit 2; }
out=target/bench/$(date -u +%Y%m%dT%H%M%SZ)
mkdir -p "$out"
{
  echo "date: $(date -u '+%Y-%m-%d %H:%M UTC')"
  echo "cpu: $(lscpu | sed -n 's/^Model name: *//p' | head -1), $(nproc) CPUs"
  echo "kernel: $(uname -sr)"
  echo "rustc: $(rustc --version 2>/dev/null || echo '?')"
  echo "load before: $(cut -d' ' -f1-3 /proc/loadavg)"
  echo "commit: $(git rev-parse --short HEAD 2>/dev/null || echo '?')"
} > "$out/machine.txt"
for robot in puma560 panda; do
  echo "sroc bench --robot $robot …" >&2
  "$sroc" bench --robot "$robot" --callgrind --json "$@" > "$out/$robot.json"
done
for robot in planar2 robots/planar3.toml; do
  name=$(basename "$robot" .toml)
  echo "sroc bench --robot $robot --kernels-only …" >&2
  "$sroc" bench --robot "$robot" --kernels-only --no-anchors --callgrind --json "$@" > "$out/$name-kernels.json"
done
echo "load after: $(cut -d' ' -f1-3 /proc/loadavg)" >> "$out/machine.txt"
python3 tools/bench/summarize.py "$out" > "$out/session.md"
echo "wrote $out/session.md" >&2
