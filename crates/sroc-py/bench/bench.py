#!/usr/bin/env python3
"""Overhead and throughput of the Python bindings (a benchmark, not a test; BENCHMARKS.md).

1. Tick call overhead, for every controller at two PUMA states (inside a singular region and
   outside every region, the states, q̇ and reference of `sroc bench`): a Python loop over
   `ctl.tick(q, qd, reference)` and over `ctl.tick_command(...)`, against the Rust tick timed in
   the same process by `ctl._bench_tick` (the same controller, state and reference, no Python
   in the loop). The three are sampled in turn, `--repeats` short loops each, so they see the
   same machine load; overhead = Python − Rust, from the minima (and from the medians).
   `sroc bench --json`'s figure (another process) is listed for reference.
2. Batch throughput over `--states` random UR5 states (the same array for every contender):
   `robot.fk(Q)` + `robot.jacobian(Q)` (two batch calls), the fused `robot.fk_jacobian(Q)`, the
   same into preallocated `out=` arrays, a Python loop over Pinocchio's calls for the same two
   results (computeJointJacobians + updateFramePlacements + oMf + getFrameJacobian
   (LOCAL_WORLD_ALIGNED): one Pinocchio pass per state), and a Python loop over the bindings'
   single-state `fk_jacobian`. Sampled in turn, min and median of `--batch-repeats`.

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
UR5 = ROOT / "robots" / "ur5_robot.urdf"


def load():
    return [round(x, 2) for x in os.getloadavg()]


def interleaved(fns, repeats):
    """Samples every `fns[k]()` (a duration) in turn, `repeats` times: {k: (min, median)}."""
    samples = {k: [] for k in fns}
    for _ in range(repeats):
        for k, f in fns.items():
            samples[k].append(f())
    return {k: (float(np.min(v)), float(np.median(v))) for k, v in samples.items()}


def per_call_ns(f, args, calls):
    """A sampler: ns per call of `f(*args)` (a bound method, called directly as a control loop
    would) over a loop of `calls` calls."""
    a, b, c = args

    def sample():
        t = time.perf_counter()
        for _ in range(calls):
            f(a, b, c)
        return (time.perf_counter() - t) / calls * 1e9

    return sample


def cli_bench(sroc_bin):
    """`sroc bench --json` on the PUMA: the states and the Rust tick figures (another process)."""
    out = json.loads(subprocess.run([str(sroc_bin), "bench", "--robot", "puma560", "--no-anchors", "--json"], capture_output=True, text=True, check=True).stdout)
    rows = out["results"] if "results" in out else out["kernels"]
    return out, {r["name"]: r["ns_median"] for r in rows}


def tick_overhead(states, cli, calls, repeats):
    robot = sroc.Robot.load("puma560")
    qd = np.full(6, 0.1)
    rows = []
    for region in ("inside", "outside"):
        q = np.array(states[region]["q"])
        T = robot.fk(q)
        ref = sroc.TaskReference(T[:3, 3], T[:3, :3], velocity=[0.02, 0.01, 0.0, 0.1, 0.0, 0.0])
        for name in sroc.controller_names():
            ctl = sroc.Controller(robot, name)
            r = interleaved({
                "rust": lambda: ctl._bench_tick(q, qd, ref, calls),
                "tick": per_call_ns(ctl.tick, (q, qd, ref), calls),
                "tick_command": per_call_ns(ctl.tick_command, (q, qd, ref), calls),
            }, repeats)
            row = dict(controller=name, region=region, cli_rust_ns=cli.get(f"tick:{name}:{states[region].get('label', region)}"))
            for k, (lo, med) in r.items():
                row[f"{k}_ns_min"], row[f"{k}_ns_median"] = lo, med
            for k in ("tick", "tick_command"):
                row[f"{k}_overhead_ns_min"] = r[k][0] - r["rust"][0]
                row[f"{k}_overhead_ns_median"] = r[k][1] - r["rust"][1]
            rows.append(row)
    # The bare cost of a call with one array in and one out.
    q = np.array(states["outside"]["q"])
    g = robot.gravity

    def bare_loop():
        t = time.perf_counter()
        for _ in range(calls):
            g(q)
        return (time.perf_counter() - t) / calls * 1e9

    bare = interleaved({"gravity": bare_loop}, repeats)["gravity"]
    return rows, bare


def throughput(states, repeats):
    import pinocchio as pin

    robot = sroc.Robot.load(str(UR5))
    model = pin.buildModelFromUrdf(str(UR5))
    data = model.createData()
    fid = model.getFrameId("wrist_3_link")
    Q = np.random.default_rng(1).uniform(-3, 3, (states, 6))
    LWA = pin.LOCAL_WORLD_ALIGNED
    T_out, J_out = np.empty((states, 4, 4)), np.empty((states, 6, 6))

    def timed(f):
        def sample():
            t = time.perf_counter()
            f()
            return time.perf_counter() - t

        return sample

    def pin_loop():
        for q in Q:
            pin.computeJointJacobians(model, data, q)
            pin.updateFramePlacements(model, data)
            data.oMf[fid].homogeneous
            pin.getFrameJacobian(model, data, fid, LWA)

    fkj = robot.fk_jacobian

    def sroc_loop():
        for q in Q:
            fkj(q)

    r = interleaved({
        "sroc_two_batch_calls": timed(lambda: (robot.fk(Q), robot.jacobian(Q))),
        "sroc_fused": timed(lambda: robot.fk_jacobian(Q)),
        "sroc_fused_out": timed(lambda: robot.fk_jacobian(Q, out=(T_out, J_out))),
        "pinocchio_python_loop": timed(pin_loop),
        "sroc_python_loop_fused_single": timed(sroc_loop),
    }, repeats)
    # The same numbers: fused = unfused bit for bit, and Pinocchio agrees.
    T, J = robot.fk_jacobian(Q)
    assert np.array_equal(T, robot.fk(Q)) and np.array_equal(J, robot.jacobian(Q))
    for i in (0, 7, states // 2, states - 1):
        pin.computeJointJacobians(model, data, Q[i])
        pin.updateFramePlacements(model, data)
        assert np.allclose(J[i], pin.getFrameJacobian(model, data, fid, LWA), atol=1e-12)
        assert np.allclose(T[i], data.oMf[fid].homogeneous, atol=1e-12)
    out = dict(states=states, repeats=repeats, seconds={k: dict(min=v[0], median=v[1]) for k, v in r.items()})
    pin_t = r["pinocchio_python_loop"]
    out["ratio_vs_pinocchio"] = {
        k: dict(min=pin_t[0] / r[k][0], median=pin_t[1] / r[k][1]) for k in ("sroc_two_batch_calls", "sroc_fused", "sroc_fused_out")
    }
    return out


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--sroc", default=ROOT / "target" / "release" / "sroc", help="the sroc binary (for its states and reference figures)")
    p.add_argument("--states", type=int, default=100_000)
    p.add_argument("--calls", type=int, default=200, help="ticks per timed loop (short: a loop that runs undisturbed is likelier)")
    p.add_argument("--repeats", type=int, default=200, help="timed loops per tick variant")
    p.add_argument("--batch-repeats", type=int, default=9)
    p.add_argument("--json", action="store_true")
    a = p.parse_args()
    info = dict(python=sys.version.split()[0], numpy=np.__version__, sroc=sroc.__version__, cpus=os.cpu_count(),
                rayon_threads=os.environ.get("RAYON_NUM_THREADS", "default (one per CPU)"))
    load0 = load()
    states, cli = cli_bench(a.sroc)
    rows, bare = tick_overhead(states, cli, a.calls, a.repeats)
    load1 = load()
    tp = throughput(a.states, a.batch_repeats)
    load2 = load()
    if a.json:
        print(json.dumps(dict(info=info, load_before=load0, load_after_ticks=load1, load_after_batch=load2, ticks=rows,
                              bare_call_ns=dict(min=bare[0], median=bare[1]), throughput=tp), indent=2))
        return 0
    print(f"{info}; load average before {load0}, after the ticks {load1}, after the batch {load2}")
    print("tick (ns per call; min / median of the samples; overhead = Python - Rust in this process)")
    print(f"{'controller':<11} {'region':<8} {'rust':>11} {'tick':>11} {'tick_command':>12}   "
          f"{'overhead tick':>13} {'tick_command':>12}  {'sroc bench':>10}")
    for r in rows:
        def pair(k):
            return f"{r[k + '_ns_min']:>5.0f}/{r[k + '_ns_median']:<5.0f}"

        def over(k):
            return f"{r[k + '_overhead_ns_min']:>5.0f}/{r[k + '_overhead_ns_median']:<5.0f}"

        print(f"{r['controller']:<11} {r['region']:<8} {pair('rust')} {pair('tick')} {pair('tick_command'):>12}   "
              f"{over('tick'):>13} {over('tick_command'):>12}  {r['cli_rust_ns'] or 0:>10.0f}")
    print(f"bare call robot.gravity(q): {bare[0]:.0f} / {bare[1]:.0f} ns")
    print(f"fk + jacobian over {tp['states']} UR5 states (ms, min / median of {tp['repeats']}; ratio = Pinocchio loop / this):")
    for k, v in tp["seconds"].items():
        ratio = tp["ratio_vs_pinocchio"].get(k)
        extra = f"   {ratio['min']:.1f}x / {ratio['median']:.1f}x" if ratio else ""
        print(f"  {k:<32} {v['min'] * 1e3:8.1f} / {v['median'] * 1e3:8.1f}{extra}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
