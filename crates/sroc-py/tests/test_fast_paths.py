"""The lean calls of the bindings (issue 12's overhead budgets): the fused `robot.fk_jacobian`,
`out=` arrays, `ctl.tick_command`, and the fast reading of joint vectors. Each must give the
same numbers as the plain calls (bit for bit) and reject bad shapes and dtypes with a
`ValueError` that names the argument."""
import numpy as np
import pytest

import sroc
from conftest import UR5, states

ROBOTS = ["puma560", "planar2", str(UR5)]


def batch(r, m=257, seed=3):
    return np.array([s[0] for s in states(r.dof, m, seed)])


@pytest.mark.parametrize("name", ROBOTS)
@pytest.mark.parametrize("frame, local", [(None, False), ("flange", False), (None, True), (2, True)])
def test_fk_jacobian_equals_the_separate_calls(name, frame, local):
    r = sroc.Robot.load(name)
    Q = batch(r)
    T, J = r.fk_jacobian(Q, frame, local)
    assert T.dtype == np.float64 and J.dtype == np.float64
    assert T.shape == (len(Q), 4, 4) and J.shape == (len(Q), 6, r.dof)
    assert T.flags.c_contiguous and J.flags.c_contiguous and T.flags.writeable
    assert np.array_equal(T, r.fk(Q, frame)) and np.array_equal(J, r.jacobian(Q, frame, local))
    for i in (0, 100, len(Q) - 1):
        t, j = r.fk_jacobian(Q[i], frame=frame, local=local)
        assert t.shape == (4, 4) and j.shape == (6, r.dof)
        assert np.array_equal(t, T[i]) and np.array_equal(j, J[i])
        assert np.array_equal(t, r.fk(Q[i], frame)) and np.array_equal(j, r.jacobian(Q[i], frame, local))


def test_fk_jacobian_small_and_empty_batches_and_inputs():
    r = sroc.Robot.load("puma560")
    Q = batch(r, 5)
    T, J = r.fk_jacobian(Q)
    for i in range(5):  # a batch shorter than one parallel block, and one row
        assert np.array_equal(T[i], r.fk(Q[i])) and np.array_equal(J[i], r.jacobian(Q[i]))
    T1, J1 = r.fk_jacobian(Q[:1])
    assert T1.shape == (1, 4, 4) and np.array_equal(T1[0], T[0]) and np.array_equal(J1[0], J[0])
    T0, J0 = r.fk_jacobian(np.zeros((0, 6)))
    assert T0.shape == (0, 4, 4) and J0.shape == (0, 6, 6)
    # Any array-like: lists, float32, non-contiguous and Fortran-ordered batches.
    assert np.array_equal(r.fk_jacobian(Q.tolist())[1], J)
    Q32 = Q.astype(np.float32)
    assert np.array_equal(r.fk_jacobian(Q32)[0], r.fk(Q32.astype(np.float64)))
    wide = np.repeat(Q, 2, axis=1)[:, ::2]
    assert not wide.flags.c_contiguous and np.array_equal(r.fk_jacobian(wide)[1], J)
    assert np.array_equal(r.fk_jacobian(np.asfortranarray(Q))[0], T)


def test_fk_jacobian_errors():
    r = sroc.Robot.load("puma560")
    with pytest.raises(ValueError, match=r"q: expected shape \(6,\) or \(m, 6\)"):
        r.fk_jacobian(np.zeros((2, 2, 6)))
    with pytest.raises(ValueError, match=r"q: expected shape \(m, 6\) \(one state per row\), got \[3, 5\]"):
        r.fk_jacobian(np.zeros((3, 5)))
    with pytest.raises(sroc.ModelError, match=r"q has 5 entries, expected 6"):
        r.fk_jacobian(np.zeros(5))
    bad = np.zeros((300, 6))
    bad[201, 4] = np.nan
    with pytest.raises(sroc.ModelError, match=r"row 201: invalid q\[4\] \(joint 5\): a finite number"):
        r.fk_jacobian(bad)
    with pytest.raises(ValueError, match=r"q: expected an array of numbers"):
        r.fk_jacobian(["a", "b", "c", "d", "e", "f"])
    with pytest.raises(ValueError, match="frame"):
        r.fk_jacobian(np.zeros(6), frame="tool")


STATE_FUNCTIONS = {
    "fk": (1, lambda r: (4, 4)),
    "jacobian": (1, lambda r: (6, r.dof)),
    "mass_matrix": (1, lambda r: (r.dof, r.dof)),
    "gravity": (1, lambda r: (r.dof,)),
    "coriolis": (2, lambda r: (r.dof,)),
    "nonlinear_effects": (2, lambda r: (r.dof,)),
    "rnea": (3, lambda r: (r.dof,)),
    "forward_dynamics": (3, lambda r: (r.dof,)),
}


@pytest.mark.parametrize("fn", sorted(STATE_FUNCTIONS))
def test_out_arrays_receive_the_same_results(fn):
    r = sroc.Robot.load("puma560")
    nargs, shape = STATE_FUNCTIONS[fn]
    st = states(r.dof, 300, 4)
    args = [np.array([s[k] for s in st]) for k in (0, 1, 3 if fn == "forward_dynamics" else 2)][:nargs]
    f = getattr(r, fn)
    want = f(*args)
    out = np.full((300, *shape(r)), np.nan)
    got = f(*args, out=out)
    assert got is out and np.array_equal(out, want)
    one = np.full(shape(r), np.nan)
    got1 = f(*(a[7] for a in args), out=one)
    assert got1 is one and np.array_equal(one, want[7])


def test_fk_jacobian_out_and_reuse():
    r = sroc.Robot.load(str(UR5))
    Q = batch(r, 1000)
    T, J = np.empty((1000, 4, 4)), np.empty((1000, 6, 6))
    res = r.fk_jacobian(Q, out=(T, J))
    assert res[0] is T and res[1] is J
    assert np.array_equal(T, r.fk(Q)) and np.array_equal(J, r.jacobian(Q))
    Q2 = batch(r, 1000, seed=9)
    r.fk_jacobian(Q2, out=(T, J))  # the same buffers again
    assert np.array_equal(T, r.fk(Q2)) and np.array_equal(J, r.jacobian(Q2))
    t, j = np.empty((4, 4)), np.empty((6, 6))
    assert r.fk_jacobian(Q[3], out=(t, j))[0] is t and np.array_equal(t, r.fk(Q[3])) and np.array_equal(j, r.jacobian(Q[3]))


def test_out_errors_name_the_argument():
    r = sroc.Robot.load("puma560")
    Q = np.zeros((5, 6))
    with pytest.raises(ValueError, match=r"out: expected shape \(5, 4, 4\), got \(4, 4, 4\)"):
        r.fk(Q, out=np.empty((4, 4, 4)))
    with pytest.raises(ValueError, match=r"out: expected shape \(4, 4\), got \(5, 4, 4\)"):
        r.fk(Q[0], out=np.empty((5, 4, 4)))
    with pytest.raises(ValueError, match=r"out: expected a float64 array of shape \(5, 6\), got an array of dtype float32"):
        r.gravity(Q, out=np.empty((5, 6), np.float32))
    with pytest.raises(ValueError, match=r"out: expected a float64 array of shape \(5, 6, 6\), got a list"):
        r.jacobian(Q, out=[[0.0] * 6] * 6)
    with pytest.raises(ValueError, match=r"out: expected a C-contiguous array"):
        r.gravity(Q, out=np.empty((5, 12))[:, ::2])
    ro = np.empty((5, 6))
    ro.flags.writeable = False
    with pytest.raises(ValueError, match=r"out: cannot write into it"):
        r.gravity(Q, out=ro)
    with pytest.raises(ValueError, match=r"out: cannot write into it"):  # the input itself
        r.gravity(Q, out=Q)
    with pytest.raises(ValueError, match=r"out: expected a tuple \(T, J\)"):
        r.fk_jacobian(Q, out=np.empty((5, 4, 4)))
    with pytest.raises(ValueError, match=r"out: expected a tuple \(T, J\)"):
        r.fk_jacobian(Q, out=(np.empty((5, 4, 4)),))
    with pytest.raises(ValueError, match=r"out\[1\]: expected shape \(5, 6, 6\), got \(5, 4, 4\)"):
        r.fk_jacobian(Q, out=(np.empty((5, 4, 4)), np.empty((5, 4, 4))))
    with pytest.raises(ValueError, match=r"out\[0\]: expected a float64 array"):
        r.fk_jacobian(Q, out=(np.empty((5, 4, 4), np.float32), np.empty((5, 6, 6))))
    with pytest.raises(TypeError):
        r.fk(Q, None, np.empty((5, 4, 4)))  # out is keyword-only


def reference(r, q):
    T = r.fk(q)
    return sroc.TaskReference(T[:3, 3] + [0.01, -0.02, 0.015], T[:3, :3], velocity=[0.02, 0.01, 0.0, 0.1, 0.0, 0.0])


@pytest.mark.parametrize("name", sroc.controller_names())
def test_tick_command_equals_tick(name):
    r = sroc.Robot.load("puma560")
    a, b = sroc.Controller(r, name), sroc.Controller(r, name)
    for k, (q, qd, _, _) in enumerate(states(6, 12, 5) + [(r.pose("qz"), np.zeros(6), 0, 0)]):
        ref = reference(r, q)
        cmd, d = a.tick(q, qd, ref)
        assert isinstance(d, sroc.Diagnostics) and cmd.shape == (6,) and cmd.dtype == np.float64
        got = b.tick_command(q, qd, ref)
        assert got.shape == (6,) and got.dtype == np.float64 and np.array_equal(got, cmd), k
    with pytest.raises(TypeError):
        a.tick_command(q, qd, ref, out=np.empty(6))


def test_tick_inputs_any_array_like_same_result():
    r = sroc.Robot.load("puma560")
    q, qd = np.array([0.3, -0.5, 0.4, 0.7, 1.1, -0.4]), np.array([0.1, -0.2, 0.3, 0.0, 0.5, -0.1])
    ref = reference(r, q)
    want = sroc.SrOsc(r).tick_command(q, qd, ref)
    strided = np.empty(12)
    strided[::2] = q
    for qq, qqd in [(list(q), list(qd)), (tuple(q), tuple(qd)),
                    (strided[::2], qd), (q[None, :][0], np.ascontiguousarray(qd[::-1])[::-1]),
                    (q.astype(">f8"), qd), ([float(x) for x in q], [np.float64(x) for x in qd])]:
        assert np.array_equal(sroc.SrOsc(r).tick_command(qq, qqd, ref), want)
        assert np.array_equal(sroc.SrOsc(r).tick(qq, qqd, ref)[0], want)
    assert np.array_equal(sroc.Osc(r).tick_command([0, 0, 0, 0, 0, 0], [0] * 6, ref), sroc.Osc(r).tick_command(np.zeros(6), np.zeros(6), ref))
    c = sroc.SrOsc(r)
    with pytest.raises(sroc.ModelError, match=r"q has 5 entries, expected 6"):
        c.tick(q[:5], qd, ref)
    with pytest.raises(sroc.ModelError, match=r"qd has 7 entries, expected 6"):
        c.tick_command(q, list(qd) + [0.0], ref)
    with pytest.raises(sroc.ModelError, match=r"invalid qd\[1\] \(joint 2\): a finite number"):
        c.tick_command(q, [0, np.inf, 0, 0, 0, 0], ref)
    with pytest.raises(ValueError, match=r"q: expected a 1-D array of 6 joint values, got shape \[1, 6\]"):
        c.tick(q[None, :], qd, ref)
    with pytest.raises(ValueError, match=r"q: expected an array of numbers"):
        c.tick("abcdef", qd, ref)
    with pytest.raises(TypeError, match="TaskReference"):
        c.tick(q, qd, "reference")


def test_diagnostics_of_successive_ticks_are_independent():
    """The Diagnostics objects come from a free list: an earlier one must keep its values."""
    r = sroc.Robot.load("puma560")
    c = sroc.SrOsc(r)
    qz = r.pose("qz")
    _, d1 = c.tick(qz, np.zeros(6), sroc.TaskReference.hold(r, qz))
    kept = (d1.active, d1.task_rank, d1.null_command.copy(), d1.condition)
    ds = [c.tick(q, qd, reference(r, q))[1] for q, qd, _, _ in states(6, 50, 6)]
    del ds
    assert d1.active == kept[0] == ["wrist"] and d1.task_rank == kept[1] == 5 and d1.condition == kept[3]
    assert np.array_equal(d1.null_command, kept[2])


def test_bench_tick_times_the_rust_tick():
    r = sroc.Robot.load("puma560")
    q = r.pose("qn")
    ns = sroc.SrOsc(r)._bench_tick(q, np.full(6, 0.1), reference(r, q), 50)
    assert isinstance(ns, float) and 0 < ns < 1e7


def test_recorder_and_singularities_take_any_array_like():
    r = sroc.Robot.load("puma560")
    q = [0.3, -0.5, 0.4, 0.7, 1.1, -0.4]
    assert np.array_equal(r.singularities(q).singular_values, r.singularities(np.array(q)).singular_values)
    assert np.array_equal(r.measures(tuple(q)).task_jacobian, r.jacobian(np.array(q)))
    assert np.array_equal(sroc.TaskReference.hold(r, q).pose, r.fk(q))


def test_task_reference_reads_any_array_like_the_same():
    r = sroc.Robot.load("puma560")
    T = r.fk(np.array([0.3, -0.5, 0.4, 0.7, 1.1, -0.4]))
    p, R, v = T[:3, 3], T[:3, :3], np.array([0.02, 0.01, 0.0, 0.1, 0.0, 0.0])
    want = sroc.TaskReference(p.copy(), R.copy(), velocity=v, acceleration=v * 2)
    for args in [(p, R), (list(p), R.tolist()), (tuple(p), np.asfortranarray(R)), (p[None, :][0], R.T.copy().T), (np.repeat(p, 2)[::2], R)]:
        got = sroc.TaskReference(*args, velocity=list(v), acceleration=v * 2)
        assert np.array_equal(got.pose, want.pose) and np.array_equal(got.velocity, want.velocity)
        assert np.array_equal(got.acceleration, want.acceleration)
    assert np.array_equal(sroc.TaskReference.from_pose(np.asfortranarray(T)).pose, T)
    assert np.array_equal(sroc.TaskReference.from_pose(T.tolist()).pose, T)
    assert np.array_equal(sroc.Preview(0.2, p, R).rotation, R)
    with pytest.raises(ValueError, match=r"position: expected shape \(3,\), got \[4\]"):
        sroc.TaskReference(np.zeros(4), R)
    with pytest.raises(ValueError, match=r"rotation: expected a 3×3 rotation matrix, got shape \[4, 4\]"):
        sroc.TaskReference(p, T)
    with pytest.raises(ValueError, match=r"acceleration: expected shape \(6,\).*got \[2, 3\]"):
        sroc.TaskReference(p, R, acceleration=np.zeros((2, 3)))
    with pytest.raises(ValueError, match=r"velocity: entry 2: expected a finite number"):
        sroc.TaskReference(p, R, velocity=[0, 0, np.nan, 0, 0, 0])
    with pytest.raises(ValueError, match=r"pose: expected the last row"):
        sroc.TaskReference.from_pose(np.ones((4, 4)))
