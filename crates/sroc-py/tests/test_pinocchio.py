"""The bindings against Pinocchio (an independent implementation) at random states: the AKB PUMA
560 built in Pinocchio from its modified-DH table (docs/puma560.md §1, as tools/fixtures does),
and the UR5 URDF parsed by Pinocchio's own URDF reader."""
import numpy as np
import pinocchio as pin
import pytest

import sroc
from conftest import UR5, close, states

PI = np.pi
AKB = dict(
    alpha=[0, -PI / 2, 0, PI / 2, -PI / 2, PI / 2], a=[0, 0, 0.4318, -0.0203, 0, 0], d=[0, 0.2435, -0.0934, 0.4331, 0, 0],
    m=[0, 17.4, 4.8, 0.82, 0.34, 0.09],
    r=[[0, 0, 0], [0.068, 0.006, -0.016], [0, -0.070, 0.014], [0, 0, -0.019], [0, 0, 0], [0, 0, 0.032]],
    I=[[0, 0, 0.35], [0.13, 0.524, 0.539], [0.066, 0.0125, 0.066], [1.8e-3, 1.8e-3, 1.3e-3], [0.3e-3, 0.3e-3, 0.4e-3],
       [0.15e-3, 0.15e-3, 0.04e-3]],
    Jm=[291e-6, 409e-6, 299e-6, 35e-6, 35e-6, 35e-6], G=[-62.6111, 107.815, -53.7063, 76.0364, 71.923, 76.686],
)


def pin_puma():
    """Joint i frame = MDH frame i, placement Rx(alpha_{i-1}) Tx(a_{i-1}) Tz(d_i); control point: frame 6's origin."""
    model = pin.Model()
    model.gravity = pin.Motion(np.array([0, 0, -9.81]), np.zeros(3))
    parent = 0
    for i in range(6):
        place = pin.SE3(pin.utils.rotate("x", AKB["alpha"][i]), np.array([AKB["a"][i], 0, 0])) * pin.SE3(np.eye(3), np.array([0, 0, AKB["d"][i]]))
        jid = model.addJoint(parent, pin.JointModelRZ(), place, f"j{i + 1}")
        model.appendBodyToJoint(jid, pin.Inertia(AKB["m"][i], np.array(AKB["r"][i], float), np.diag(AKB["I"][i])), pin.SE3.Identity())
        parent = jid
    model.addFrame(pin.Frame("cp", parent, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
    model.armature = np.array([g * g * j for g, j in zip(AKB["G"], AKB["Jm"])])
    return model, model.getFrameId("cp")


def pin_ur5():
    model = pin.buildModelFromUrdf(str(UR5))
    return model, model.getFrameId("wrist_3_link")


def pin_values(model, fid, q, qd, qdd, tau):
    data = model.createData()
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    out = dict(fk=data.oMf[fid].homogeneous.copy(), jacobian=pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED).copy())
    M = pin.crba(model, data, q)
    out["mass_matrix"] = np.triu(M) + np.triu(M, 1).T
    g = pin.computeGeneralizedGravity(model, data, q).copy()
    out["gravity"] = g
    out["coriolis"] = pin.rnea(model, data, q, qd, np.zeros_like(q)) - g
    out["rnea"] = pin.rnea(model, data, q, qd, qdd).copy()
    out["forward_dynamics"] = pin.aba(model, data, q, qd, tau).copy()
    return out


@pytest.mark.parametrize("name, build", [("puma560", pin_puma), (str(UR5), pin_ur5)])
def test_kinematics_and_dynamics_equal_pinocchio(name, build):
    r = sroc.Robot.load(name)
    model, fid = build()
    assert model.nq == r.dof
    assert np.all(r.viscous == 0)  # Pinocchio's ABA has no friction: compare frictionless robots
    st = states(r.dof, 40, 20261216)
    Q, QD, QDD, TAU = (np.array([s[k] for s in st]) for k in range(4))
    ours = dict(fk=r.fk(Q), jacobian=r.jacobian(Q), mass_matrix=r.mass_matrix(Q), gravity=r.gravity(Q),
                coriolis=r.coriolis(Q, QD), rnea=r.rnea(Q, QD, QDD), forward_dynamics=r.forward_dynamics(Q, QD, TAU))
    worst = {}
    for i, (q, qd, qdd, tau) in enumerate(st):
        ref = pin_values(model, fid, q, qd, qdd, tau)
        for k, v in ref.items():
            worst[k] = max(worst.get(k, 0.0), close(ours[k][i], v, 1e-9))
    print(name, {k: f"{v:.1e}" for k, v in worst.items()})


def test_singularity_measures_equal_pinocchio_svd():
    """det J, manipulability and the singular values from Pinocchio's Jacobian (numpy SVD)."""
    r = sroc.Robot.load(str(UR5))
    model, fid = pin_ur5()
    data = model.createData()
    for q, _, _, _ in states(r.dof, 20, 7):
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        J = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
        m = r.measures(q)
        close(m.singular_values, np.linalg.svd(J, compute_uv=False), 1e-9)
        close(m.s, np.linalg.det(J), 1e-9)
        close(m.manipulability, np.sqrt(abs(np.linalg.det(J @ J.T))), 1e-9)
    # At q5 = 0 the UR5's wrist axes 4 and 6 align: one lost direction, rotation about them.
    q = np.array([0.0, -1.2, 1.5, -1.9, 0.0, 0.0])
    s = r.singularities(q)
    assert s.rank_loss == 1 and s.catalog == "svd"
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    J = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
    assert np.linalg.norm(J.T @ s.lost_directions[0]) < 1e-9
