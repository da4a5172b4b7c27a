#!/usr/bin/env python3
"""Markdown tables of one benchmark session (tools/bench/session.sh) for BENCHMARKS.md.

Usage: python3 tools/bench/summarize.py DIR    (DIR holds machine.txt and the `sroc bench
--json` files: <robot>.json with anchors, <robot>-kernels.json for the per-joint-count table)

Standard library only. Times are ns per call (min / median over batches of >= 20 us), Ir is
instructions per call (callgrind), ratios are sroc / anchor.
"""
import json
import sys
from pathlib import Path


def fmt(x, digits=0):
    return "-" if x is None else f"{x:.{digits}f}"


def kernels_table(v):
    lines = [
        "| kernel | sroc min / median (ns) | sroc Ir | anchor item | anchor min / median (ns) | anchor Ir | ratio median | ratio min | ratio Ir |",
        "|---|---:|---:|---|---:|---:|---:|---:|---:|",
    ]
    for r in v["results"]:
        if r["kind"] != "kernel":
            continue
        head = f"| `{r['name']}` | {fmt(r['ns_min'])} / {fmt(r['ns_median'])} | {fmt(r['ir_per_call'])} "
        if not r["compare"]:
            lines.append(head + "| — | | | | | |")
        for c in r["compare"]:
            lines.append(
                head + f"| {c['anchor']} `{c['item']}` | {fmt(c['ns_min'])} / {fmt(c['ns_median'])} | {fmt(c['ir_per_call'])} "
                f"| **{fmt(c['ratio_median'], 2)}** | {fmt(c['ratio_min'], 2)} | **{fmt(c['ratio_ir'], 2)}** |"
            )
    return "\n".join(lines)


def ticks_table(v):
    states = [s["label"] for s in v["states"]]
    ticks = {(r["controller"], r["state"]): r for r in v["results"] if r["kind"] == "tick"}
    controllers = list(dict.fromkeys(r["controller"] for r in v["results"] if r["kind"] == "tick"))
    lines = [
        "Each cell: median ns (Ir) and, against the anchor's plain OSC tick, ratio of medians / ratio of minima / ratio of Ir"
        " (the minima hold still on a noisy machine, the medians do not).",
        "",
        "| controller | " + " | ".join(f"`{s}`" for s in states) + " |",
        "|---|" + "---:|" * len(states),
    ]
    for c in controllers:
        cells = []
        for s in states:
            r = ticks.get((c, s))
            if r is None:
                cells.append("")
                continue
            cell = f"{fmt(r['ns_median'])} ({fmt(r['ir_per_call'])})"
            for cmp in r["compare"]:
                cell += f"<br>{fmt(cmp['ratio_median'], 2)} / {fmt(cmp['ratio_min'], 2)} / {fmt(cmp['ratio_ir'], 2)}"
            cells.append(cell)
        lines.append(f"| `{c}` | " + " | ".join(cells) + " |")
    lines.append("")
    for s in v["states"]:
        q = ", ".join(f"{x:.4g}" for x in s["q"])
        active = ", ".join(s["active"]) or "none"
        lines.append(f"* `{s['label']}`: q = [{q}], active: {active}, sr-osc blend {s['blend']:.2f}")
    return "\n".join(lines)


def anchors_table(v):
    lines = ["| anchor | item | min / median / max (ns) | each run's median (ns) | Ir |", "|---|---|---:|---|---:|"]
    for a in v["anchors"]:
        for i in a["items"]:
            runs = " / ".join(fmt(x) for x in i.get("run_medians", []))
            lines.append(f"| {a['anchor']} | `{i['name']}` | {fmt(i['ns_min'])} / {fmt(i['ns_median'])} / {fmt(i['ns_max'])} | {runs} | {fmt(i['ir_per_call'])} |")
    return "\n".join(lines)


def per_dof_table(runs):
    robots = sorted(runs, key=lambda v: v["dof"])
    names = [r["name"] for r in robots[0]["results"] if r["kind"] == "kernel"]
    lines = [
        "Median ns (Ir) per call.",
        "",
        "| kernel | " + " | ".join(f"{v['robot']} ({v['dof']})" for v in robots) + " |",
        "|---|" + "---:|" * len(robots),
    ]
    for n in names:
        cells = []
        for v in robots:
            r = next((r for r in v["results"] if r["name"] == n), None)
            cells.append("" if r is None else f"{fmt(r['ns_median'])} ({fmt(r['ir_per_call'])})")
        lines.append(f"| `{n}` | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main():
    if len(sys.argv) != 2 or not Path(sys.argv[1]).is_dir():
        sys.exit("usage: summarize.py DIR")
    d = Path(sys.argv[1])
    out = []
    if (d / "machine.txt").exists():
        out += ["```", (d / "machine.txt").read_text().strip(), "```", ""]
    full = {}
    for f in sorted(d.glob("*.json")):
        v = json.loads(f.read_text())
        if not f.stem.endswith("-kernels"):
            full[v["robot"]] = v
    per_dof = []
    for f in sorted(d.glob("*.json")):
        v = json.loads(f.read_text())
        if f.stem.endswith("-kernels") or v["robot"] in full:
            per_dof.append(v)
    for robot, v in full.items():
        p = v["protocol"]
        out += [
            f"## {robot} ({v['dof']} joints)",
            "",
            f"{p['rounds']} rounds, {p['seconds_per_item']} s per item, callgrind {p['callgrind_calls']} calls, core {p['core']}.",
            "",
            "### Kernels",
            "",
            kernels_table(v),
            "",
            "### Ticks",
            "",
            ticks_table(v),
            "",
            "### Anchors (runs before each round and after the last)",
            "",
            anchors_table(v),
            "",
        ]
    if per_dof:
        out += ["## Kernels per joint count", "", per_dof_table(per_dof), ""]
    print("\n".join(out))


if __name__ == "__main__":
    main()
