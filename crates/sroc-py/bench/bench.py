#!/usr/bin/env python3
"""Overhead and throughput of the Python bindings (a benchmark, not a test; BENCHMARKS.md).

1. Tick call overhead: one `ctl.tick(q, qd, reference)` from Python against the Rust tick timed by
   `sroc bench --json` at the same states (inside and outside a singular region, the same q̇ and
   reference), for every controller. Overhead = Python − Rust (median of repeats).
2. Batch throughput: `robot.fk(Q)` + `robot.jacobian(Q)` over 10⁵ states (GIL released, rows in
   parallel) against a Python loop over Pinocchio's calls for the same quantities
   (computeJointJacobians + updateFramePlacements + oMf + getFrameJacobian(LOCAL_WORLD_ALIGNED)),
   and against a Python loop over the bindings' single-state calls.

    python crates/sroc-py/bench/bench.py [--sroc target/release/sroc] [--states 100000] [--json]
"""
import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

import sroc

ROOT = Path(__file__).resolve().parents[3]


def best_of(f, repeats=7):
    """Median wall time of `f()` over `repeats` runs (s)."""
    ts = []
    for _ in range(repeats):
        t = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t)
    return float(np.median(ts))


def tick_overhead(sroc_bin):
    out = json.loads(subprocess.run([str(sroc_bin), "bench", "--robot", "puma560", "--no-anchors", "--json"], capture_output=True, text=True, check=True).stdout)
    rust = {r["name"]: r["ns_median"] for r in out["results"]} if "results" in out else {r["name"]: r["ns_median"] for r in out["kernels"]}
    robot = sroc.Robot.load("puma560")
    qd = np.full(6, 0.1)
    rows = []
    calls = 20000
    for region in ("inside", "outside"):
        q = np.array(out[region]["q"])
        T = robot.fk(q)
        ref = sroc.TaskReference(T[:3, 3], T[:3, :3], velocity=[0.02, 0.01, 0.0, 0.1, 0.0, 0.0])
        for name in sroc.controller_names():
            ctl = sroc.Controller(robot, name)
            tick = ctl.tick

            def loop():
                for _ in range(calls):
                    tick(q, qd, ref)

            py_ns = best_of(loop, 5) / calls * 1e9
            rs_ns = rust[f"tick:{name}:{out[region]['label']}"]
            rows.append(dict(controller=name, region=region, python_ns=py_ns, rust_ns=rs_ns, overhead_ns=py_ns - rs_ns))
    # The bare cost of a call with one array in and one out.
    q = np.array(out["outside"]["q"])
    g = robot.gravity

    def loop_g():
        for _ in range(calls):
            g(q)

    bare = best_of(loop_g, 5) / calls * 1e9
    return rows, bare, rust.get("rnea")


def throughput(states):
    import pinocchio as pin

    robot = sroc.Robot.load(str(ROOT / "robots" / "urdf" / "ur5_robot.urdf"))
    model = pin.buildModelFromUrdf(str(ROOT / "robots" / "urdf" / "ur5_robot.urdf"))
    data = model.createData()
    fid = model.getFrameId("wrist_3_link")
    Q = np.random.default_rng(1).uniform(-3, 3, (states, 6))
    sroc_batch = best_of(lambda: (robot.fk(Q), robot.jacobian(Q)), 5)
    LWA = pin.LOCAL_WORLD_ALIGNED

    def pin_loop():
        for q in Q:
            pin.computeJointJacobians(model, data, q)
            pin.updateFramePlacements(model, data)
            data.oMf[fid].homogeneous
            pin.getFrameJacobian(model, data, fid, LWA)

    pin_time = best_of(pin_loop, 3)

    def sroc_loop():
        for q in Q:
            robot.fk(q)
            robot.jacobian(q)

    sroc_loop_time = best_of(sroc_loop, 3)
    # Same numbers (Pinocchio as the reference).
    pin.computeJointJacobians(model, data, Q[7])
    pin.updateFramePlacements(model, data)
    assert np.allclose(robot.jacobian(Q)[7], pin.getFrameJacobian(model, data, fid, LWA), atol=1e-12)
    return dict(states=states, sroc_batch_s=sroc_batch, pinocchio_python_loop_s=pin_time, sroc_python_loop_s=sroc_loop_time,
                ratio_vs_pinocchio=pin_time / sroc_batch, ratio_vs_sroc_loop=sroc_loop_time / sroc_batch)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--sroc", default=ROOT / "target" / "release" / "sroc")
    p.add_argument("--states", type=int, default=100_000)
    p.add_argument("--json", action="store_true")
    a = p.parse_args()
    rows, bare, _ = tick_overhead(a.sroc)
    tp = throughput(a.states)
    if a.json:
        print(json.dumps(dict(ticks=rows, bare_call_ns=bare, throughput=tp, cpus=os.cpu_count()), indent=2))
        return 0
    print(f"{'controller':<12} {'region':<8} {'python ns':>10} {'rust ns':>8} {'overhead ns':>12}")
    for r in rows:
        print(f"{r['controller']:<12} {r['region']:<8} {r['python_ns']:>10.0f} {r['rust_ns']:>8.0f} {r['overhead_ns']:>12.0f}")
    print(f"bare call robot.gravity(q): {bare:.0f} ns")
    print(f"fk + jacobian over {tp['states']} states: sroc batch {tp['sroc_batch_s'] * 1e3:.1f} ms, "
          f"Pinocchio Python loop {tp['pinocchio_python_loop_s'] * 1e3:.0f} ms ({tp['ratio_vs_pinocchio']:.1f}x), "
          f"sroc Python loop {tp['sroc_python_loop_s'] * 1e3:.0f} ms ({tp['ratio_vs_sroc_loop']:.1f}x)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
