// Anchor: MuJoCo C-API step timings on this machine, in sroc bench's anchor protocol
// (anchor.hpp; BENCHMARKS.md). The model is the MJCF `sroc export mjcf` writes for the robot
// (same bodies, inertias, armature, damping; contacts disabled), compiled in by path:
//   -DROBOT='"puma560"' -DMODEL_XML='"…/mujoco_puma560.xml"'
// Set-up, to match sroc's plant (sroc-sim: no contacts, no joint-limit or other constraints):
// timestep 0.2 ms, the constraint solver disabled (mjDSBL_CONSTRAINT: random states beyond a
// joint's range would otherwise add limit constraints), control clamping left on (no effect:
// the torques are within range).
// Items, each from a state of the pool (qpos, qvel uniform in [-3, 3], ctrl = torque uniform
// in [-3, 3]) copied into mjData first:
//   step_rk4    mj_step with opt.integrator = mjINT_RK4 (4 forward evaluations)
//   step_euler  mj_step with opt.integrator = mjINT_EULER (semi-implicit Euler; joint damping
//               integrated implicitly when the model has damping)
//   forward     mj_forward (the whole forward dynamics of one state)
#include <mujoco/mujoco.h>
#include <random>
#include "anchor.hpp"

#ifndef ROBOT
#error "define ROBOT and MODEL_XML"
#endif

int main(int argc, char** argv) {
  anchor::Harness h(argc, argv, std::string("mujoco-") + mj_versionString(), ROBOT);
  char err[1000] = "";
  mjModel* m = mj_loadXML(MODEL_XML, nullptr, err, sizeof err);
  if (!m) {
    std::fprintf(stderr, "error: cannot load %s: %s\n", MODEL_XML, err);
    return 1;
  }
  m->opt.timestep = 2e-4;
  m->opt.disableflags |= mjDSBL_CONSTRAINT | mjDSBL_CONTACT;
  mjData* d = mj_makeData(m);
  const int nq = m->nq, nv = m->nv, nu = m->nu;
  std::mt19937 gen(1);
  std::uniform_real_distribution<double> U(-3, 3);
  std::vector<double> qs(anchor::POOL * nq), vs(anchor::POOL * nv), us(anchor::POOL * nu);
  for (int k = 0; k < anchor::POOL; ++k) {
    for (int j = 0; j < nq; ++j) qs[k * nq + j] = U(gen);
    for (int j = 0; j < nv; ++j) vs[k * nv + j] = U(gen);
    for (int j = 0; j < nu; ++j) us[k * nu + j] = U(gen);
  }
  double& sink = h.sink;
  auto load = [&](int k) {
    mju_copy(d->qpos, &qs[k * nq], nq);
    mju_copy(d->qvel, &vs[k * nv], nv);
    mju_copy(d->ctrl, &us[k * nu], nu);
    d->time = 0;
  };
  m->opt.integrator = mjINT_RK4;
  h.item("step_rk4", [&](int k) { load(k); mj_step(m, d); sink += d->qpos[0]; });
  m->opt.integrator = mjINT_EULER;
  h.item("step_euler", [&](int k) { load(k); mj_step(m, d); sink += d->qpos[0]; });
  h.item("forward", [&](int k) { load(k); mj_forward(m, d); sink += d->qacc[0]; });
  mj_deleteData(d);
  mj_deleteModel(m);
  return h.finish();
}
