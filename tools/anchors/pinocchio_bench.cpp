// Anchor: Pinocchio (C++) timings on this machine, in sroc bench's anchor protocol
// (anchor.hpp; BENCHMARKS.md). One source, two robots, chosen at compile time:
//  * -DROBOT_PUMA560: the PUMA 560 with the AKB modified-DH parameters of
//    sroc::model::robots::puma560(), built joint by joint (no rotor inertia: timing does not
//    depend on it); frame "wrist" at joint 6's origin (sroc's control point, the wrist centre).
//  * -DROBOT_PANDA -DPANDA_MODEL='"…/pinocchio_panda_model.hpp"': Pinocchio's buildModel of the
//    repository's Panda URDF, reduced to the 7 arm joints (the finger joints locked at 0, their
//    bodies merged into the hand, as sroc's chain ending at panda_hand carries them), written
//    out joint by joint by pinocchio_urdf_model.py; frame "panda_hand_tcp" (sroc's control
//    point of robots/panda.toml). (-DURDF_PATH='"…/panda.urdf"' instead calls the C++ URDF
//    parser here; with the PyPI library it crashes: see pinocchio_urdf_model.py.)
// Items: rnea, crba, aba, nle (nonLinearEffects), jacobian (computeJointJacobians +
// updateFramePlacements + getFrameJacobian LOCAL_WORLD_ALIGNED), osc_tick (a plain
// operational-space step from Pinocchio + Eigen: CRBA, NLE, Jacobian, LLT, Λ, a full JacobiSVD
// of J; no singularity handling), and on the PUMA a few 6×6 Eigen factorisations.
#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/model.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#if defined(ROBOT_PANDA) && !defined(PANDA_MODEL)
#include <pinocchio/parsers/urdf.hpp>
#endif
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <random>
#include "anchor.hpp"

using namespace pinocchio;
typedef Eigen::Matrix<double, 6, 1> V6;
typedef Eigen::Matrix<double, 6, 6> M6;

#define STR2(x) #x
#define STR(x) STR2(x)
static const std::string VERSION = "pinocchio-" STR(PINOCCHIO_MAJOR_VERSION) "." STR(PINOCCHIO_MINOR_VERSION) "." STR(PINOCCHIO_PATCH_VERSION);

#ifdef ROBOT_PUMA560
static const char* ROBOT = "puma560";
static const char* FRAME = "wrist";
static Model build() {
  Model model;
  const double al[6] = {0, -M_PI / 2, 0, M_PI / 2, -M_PI / 2, M_PI / 2};
  const double a[6] = {0, 0, 0.4318, -0.0203, 0, 0};
  const double d[6] = {0, 0.2435, -0.0934, 0.4331, 0, 0};
  const double m[6] = {0, 17.4, 4.8, 0.82, 0.34, 0.09};
  const double r[6][3] = {{0, 0, 0}, {0.068, 0.006, -0.016}, {0, -0.070, 0.014}, {0, 0, -0.019}, {0, 0, 0}, {0, 0, 0.032}};
  const double I[6][3] = {{0, 0, 0.35}, {0.13, 0.524, 0.539}, {0.066, 0.0125, 0.066}, {1.8e-3, 1.8e-3, 1.3e-3}, {0.3e-3, 0.3e-3, 0.4e-3}, {0.15e-3, 0.15e-3, 0.04e-3}};
  JointIndex parent = 0;
  for (int i = 0; i < 6; ++i) {
    SE3 X = SE3(Eigen::AngleAxisd(al[i], Eigen::Vector3d::UnitX()).toRotationMatrix(), Eigen::Vector3d(a[i], 0, 0)) *
            SE3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, d[i]));
    parent = model.addJoint(parent, JointModelRZ(), X, "j" + std::to_string(i + 1));
    Eigen::Matrix3d Ic = Eigen::Vector3d(I[i][0], I[i][1], I[i][2]).asDiagonal();
    model.appendBodyToJoint(parent, Inertia(m[i], Eigen::Vector3d(r[i][0], r[i][1], r[i][2]), Ic));
  }
  model.addFrame(Frame("wrist", parent, 0, SE3::Identity(), OP_FRAME));
  return model;
}
#elif defined(ROBOT_PANDA)
static const char* ROBOT = "panda";
static const char* FRAME = "panda_hand_tcp";
#ifdef PANDA_MODEL
// build(): Pinocchio's own import of the URDF, written out joint by joint by
// pinocchio_urdf_model.py (see there why).
#include PANDA_MODEL
#else
static Model build() {
  Model full;
  pinocchio::urdf::buildModel(URDF_PATH, full);
  std::vector<JointIndex> lock;
  for (const char* j : {"panda_finger_joint1", "panda_finger_joint2"})
    if (full.existJointName(j)) lock.push_back(full.getJointId(j));
  return buildReducedModel(full, lock, neutral(full));
}
#endif
#else
#error "define ROBOT_PUMA560 or ROBOT_PANDA"
#endif

// The plain OSC tick at a fixed joint count N (as sroc's fixed-size kernels).
template <int N>
static void osc_tick(const Model& model, Data& data, FrameIndex fid, const Eigen::VectorXd& q, const Eigen::VectorXd& v, Data::Matrix6x& J, double& sink) {
  typedef Eigen::Matrix<double, N, N> MN;
  typedef Eigen::Matrix<double, 6, N> JN;
  crba(model, data, q);
  data.M.triangularView<Eigen::StrictlyLower>() = data.M.transpose().triangularView<Eigen::StrictlyLower>();
  nonLinearEffects(model, data, q, v);
  computeJointJacobians(model, data, q);
  updateFramePlacements(model, data);
  J.setZero();
  getFrameJacobian(model, data, fid, LOCAL_WORLD_ALIGNED, J);
  MN Mf = data.M;
  JN Jf = J;
  Eigen::LLT<MN> llt(Mf);
  Eigen::Matrix<double, N, 6> MinvJt = llt.solve(Jf.transpose());
  M6 Lam = (Jf * MinvJt).inverse();
  Eigen::JacobiSVD<JN> svd(Jf, Eigen::ComputeFullU | Eigen::ComputeFullV);
  V6 f = Lam * V6::Ones();
  Eigen::Matrix<double, N, 1> tau = Jf.transpose() * f + data.nle;
  sink += tau[0] + svd.singularValues()[5];
}

int main(int argc, char** argv) {
  anchor::Harness h(argc, argv, VERSION, ROBOT);
  Model model = build();
  Data data(model);
  const int n = model.nv;
  if (n != 6 && n != 7) {
    std::fprintf(stderr, "error: expected 6 or 7 joints, the model has %d\n", n);
    return 1;
  }
  const FrameIndex fid = model.getFrameId(FRAME);
  std::mt19937 gen(1);
  std::uniform_real_distribution<double> U(-3, 3);
  std::vector<Eigen::VectorXd> qs(anchor::POOL), vs(anchor::POOL), as(anchor::POOL);
  for (int k = 0; k < anchor::POOL; ++k) {
    qs[k] = Eigen::VectorXd(n), vs[k] = Eigen::VectorXd(n), as[k] = Eigen::VectorXd(n);
    for (int j = 0; j < n; ++j) qs[k][j] = U(gen), vs[k][j] = U(gen), as[k][j] = U(gen);
  }
  double& sink = h.sink;
  Data::Matrix6x J(6, n);
  h.item("rnea", [&](int k) { rnea(model, data, qs[k], vs[k], as[k]); sink += data.tau[0]; });
  h.item("crba", [&](int k) { crba(model, data, qs[k]); sink += data.M(0, 0); });
  h.item("aba", [&](int k) { aba(model, data, qs[k], vs[k], as[k]); sink += data.ddq[0]; });
  h.item("nle", [&](int k) { nonLinearEffects(model, data, qs[k], vs[k]); sink += data.nle[0]; });
  h.item("jacobian", [&](int k) {
    computeJointJacobians(model, data, qs[k]);
    updateFramePlacements(model, data);
    J.setZero();
    getFrameJacobian(model, data, fid, LOCAL_WORLD_ALIGNED, J);
    sink += J(0, 0);
  });
  h.item("osc_tick", [&](int k) {
    if (n == 6) osc_tick<6>(model, data, fid, qs[k], vs[k], J, sink);
    else osc_tick<7>(model, data, fid, qs[k], vs[k], J, sink);
  });
  if (n == 6) {
    M6 Jf = M6::Random();
    Jf(5, 5) = 0;
    h.item("eigen_jacobisvd6", [&](int k) { Jf(0, 0) = qs[k][0]; Eigen::JacobiSVD<M6> s(Jf, Eigen::ComputeFullU | Eigen::ComputeFullV); sink += s.singularValues()[5] + s.matrixU()(0, 0); });
    h.item("eigen_bdcsvd6", [&](int k) { Jf(0, 0) = qs[k][0]; Eigen::BDCSVD<M6> s(Jf, Eigen::ComputeFullU | Eigen::ComputeFullV); sink += s.singularValues()[5] + s.matrixU()(0, 0); });
    M6 S = Jf * Jf.transpose() + M6::Identity();
    h.item("eigen_selfadjoint6", [&](int k) { S(0, 0) = 2 + qs[k][0] * qs[k][0]; Eigen::SelfAdjointEigenSolver<M6> es(S); sink += es.eigenvalues()[0] + es.eigenvectors()(0, 0); });
    h.item("eigen_inverse6", [&](int k) { S(0, 0) = 2 + qs[k][0] * qs[k][0]; M6 Si = S.inverse(); sink += Si(0, 0); });
    h.item("eigen_llt6_solve6", [&](int k) { S(0, 0) = 2 + qs[k][0] * qs[k][0]; Eigen::LLT<M6> l(S); M6 X = l.solve(Jf); sink += X(0, 0); });
  }
  return h.finish();
}
