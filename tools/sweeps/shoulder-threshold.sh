#!/usr/bin/env bash
# The UR5 shoulder crossing against the threshold s0 of the discovered shoulder singularity
# (docs/algorithm.md §4.2, "the fourth way"): for each s0, a copy of robots/ur5.catalog.toml with
# that threshold, the nominal run and a 20-draw campaign (seed 1) of sr-osc and osc-dls on
# scenarios/ur5-shoulder-crossing.toml with the discovered catalog. Writes runs/shoulder-sweep/
# and prints the table. Usage, from the repository root:
#   cargo build --release -p sroc-cli && bash tools/sweeps/shoulder-threshold.sh [S0 ...]
set -euo pipefail
cd "$(dirname "$0")/../.."
sroc=${SROC:-target/release/sroc}
[ -x "$sroc" ] || { echo "shoulder-threshold.sh: no sroc binary at $sroc (build it, or set SROC)" >&2; exit 2; }
rule=$(sed -n '/^name = "shoulder"/,/^threshold/s/^threshold = //p' robots/ur5.catalog.toml)
[ -n "$rule" ] || { echo "shoulder-threshold.sh: no shoulder threshold in robots/ur5.catalog.toml" >&2; exit 2; }
thresholds=${*:-"$rule 0.028 0.025 0.02 0.015 0.01"}
dir=runs/shoulder-sweep
mkdir -p "$dir"
for s0 in $thresholds; do
  tag=s0-$s0
  # The catalog with this threshold on the shoulder entry only.
  awk -v s0="$s0" '/^name = /{entry=$3} entry=="\"shoulder\"" && /^threshold = /{$0="threshold = " s0} {print}' \
    robots/ur5.catalog.toml > "$dir/ur5-$tag.catalog.toml"
  sed -e "s#^urdf = .*#urdf = \"../../robots/ur5_robot.urdf\"#" -e "s#^include = .*#include = \"ur5-$tag.catalog.toml\"#" \
    robots/ur5-discovered.toml > "$dir/ur5-$tag.toml"
  sed "s#^robot = .*#robot = \"ur5-$tag.toml\"#" scenarios/ur5-shoulder-crossing.toml > "$dir/shoulder-$tag.toml"
  "$sroc" simulate "$dir/shoulder-$tag.toml" --out "$dir/$tag/run" --json > "$dir/$tag.summary.json"
  "$sroc" campaign "$dir/shoulder-$tag.toml" --runs 20 --seed 1 --controllers sr-osc,osc-dls --out "$dir/$tag/campaign" > /dev/null
done
python3 - "$dir" $thresholds <<'PY'
import json, math, sys
d, ts = sys.argv[1], sys.argv[2:]
mrad = math.pi / 180 * 1000
print("| s0 [m] | controller | time in region [s] | nominal position [µm] | perturbed position median / p95 [mm] | perturbed orientation median / p95 [mrad] |")
print("|---:|---|---:|---:|---:|---:|")
for t in ts:
    c = json.load(open(f"{d}/s0-{t}/campaign/campaign.json"))["variants"]
    s = json.load(open(f"{d}/s0-{t}.summary.json"))
    for name in ["sr-osc", "osc-dls"]:
        v = c[name]; p = v["perturbed"]
        region = f'{s["time_in_region_s"]:.3f}' if name == "sr-osc" else "–"
        print(f'| {t} | {name} | {region} | {v["nominal"]["peak_position_mm"] * 1000:.2f} | '
              f'{p["peak_position_mm"]["median"]:.3f} / {p["peak_position_mm"]["p95"]:.3f} | '
              f'{p["peak_orientation_deg"]["median"] * mrad:.3f} / {p["peak_orientation_deg"]["p95"] * mrad:.3f} |')
PY
