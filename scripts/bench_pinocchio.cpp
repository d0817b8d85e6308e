// The C++ side of `armsim bench dynamics --json` (issue 30): nanoseconds per call of FK, RNEA,
// gravity, CRBA and ABA in Pinocchio's shipped library, measured as armsim measures its own: 64
// random states indexed by a mask, 20,000 calls per batch after one warm-up batch, the median of 15
// batches. Prints one JSON line with the same keys.
//
// Nothing of Pinocchio is committed; build it against the PyPI wheel (`pin`) and Debian's Eigen. The
// wheel ships no urdfdom headers, so Pinocchio's own Python parser reads the URDF and writes the
// model's joints, placements and inertias as text (scripts/pinocchio_model_txt.py):
//   python3 -m venv /tmp/pinenv && /tmp/pinenv/bin/pip install pin && apt-get install -y libeigen3-dev
//   P=/tmp/pinenv/lib/python3.11/site-packages/cmeel.prefix
//   g++ -O3 -DNDEBUG -std=c++17 scripts/bench_pinocchio.cpp -o /tmp/bench_pinocchio \
//     -I$P/include -I/usr/include/eigen3 -L$P/lib -Wl,-rpath,$P/lib \
//     -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 \
//     -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_FUSION_INVOKE_MAX_ARITY=12 \
//     -DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION -lpinocchio_default
//   /tmp/pinenv/bin/python scripts/pinocchio_model_txt.py robots/ur5/robot.urdf > /tmp/ur5.txt
//   /tmp/bench_pinocchio /tmp/ur5.txt
// (the definitions are those of the wheel's pinocchioTargets.cmake; the last links the shipped
// library's explicit instantiations, as a CMake build against it does).
// docs/measurements.md ("Dynamics") gives the figures beside armsim's, measured in alternating runs.

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <random>
#include <vector>

#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/multibody.hpp>

template <class F>
static double time_ns(F f) {
  const int per_batch = 20000;
  for (int i = 0; i < per_batch; ++i) f(i);
  std::vector<double> samples;
  for (int b = 0; b < 15; ++b) {
    auto t = std::chrono::steady_clock::now();
    for (int i = 0; i < per_batch; ++i) f(i);
    auto dt = std::chrono::steady_clock::now() - t;
    samples.push_back(std::chrono::duration<double, std::nano>(dt).count() / per_batch);
  }
  std::sort(samples.begin(), samples.end());
  return samples[samples.size() / 2];
}

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s MODEL.txt (scripts/pinocchio_model_txt.py)\n", argv[0]);
    return 2;
  }
  pinocchio::Model model;
  std::ifstream file(argv[1]);
  std::string line;
  for (int k = 1; std::getline(file, line); ++k) {
    std::istringstream in(line);
    std::string kind;
    int parent = 0;
    double r[9], p[3], mass, c[3], i[6];
    in >> kind;
    double axis[3] = {0, 0, 0};
    if (kind == "RU") in >> axis[0] >> axis[1] >> axis[2];
    in >> parent;
    for (double& v : r) in >> v;
    for (double& v : p) in >> v;
    in >> mass;
    for (double& v : c) in >> v;
    for (double& v : i) in >> v;
    if (!in) {
      std::fprintf(stderr, "%s:%d: expected TYPE PARENT R(9) p(3) mass lever(3) I(6)\n", argv[1], k);
      return 2;
    }
    Eigen::Matrix3d rot;
    rot << r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8];
    const pinocchio::SE3 placement(rot, Eigen::Vector3d(p[0], p[1], p[2]));
    const std::string name = "joint" + std::to_string(k);
    pinocchio::JointIndex id;
    if (kind == "RX") {
      id = model.addJoint(parent, pinocchio::JointModelRX(), placement, name);
    } else if (kind == "RY") {
      id = model.addJoint(parent, pinocchio::JointModelRY(), placement, name);
    } else if (kind == "RZ") {
      id = model.addJoint(parent, pinocchio::JointModelRZ(), placement, name);
    } else {
      id = model.addJoint(parent,
                          pinocchio::JointModelRevoluteUnaligned(axis[0], axis[1], axis[2]),
                          placement, name);
    }
    const pinocchio::Symmetric3 inertia(i[0], i[1], i[2], i[3], i[4], i[5]);
    model.appendBodyToJoint(id, pinocchio::Inertia(mass, Eigen::Vector3d(c[0], c[1], c[2]), inertia));
  }
  pinocchio::Data data(model);
  std::mt19937_64 rng(11);
  auto uniform = [&](double s) { return std::uniform_real_distribution<double>(-s, s)(rng); };
  std::vector<Eigen::VectorXd> q(64), qd(64), qdd(64);
  for (int k = 0; k < 64; ++k) {
    q[k] = Eigen::VectorXd(model.nq);
    qd[k] = Eigen::VectorXd(model.nv);
    qdd[k] = Eigen::VectorXd(model.nv);
    for (int i = 0; i < model.nq; ++i) q[k][i] = uniform(3.0);
    for (int i = 0; i < model.nv; ++i) qd[k][i] = uniform(2.0);
    for (int i = 0; i < model.nv; ++i) qdd[k][i] = uniform(5.0);
  }
  const Eigen::VectorXd tau = Eigen::VectorXd::Ones(model.nv);
  volatile double sink = 0.0;
  double fk = time_ns([&](int i) {
    pinocchio::forwardKinematics(model, data, q[i & 63]);
    sink = sink + data.oMi[model.njoints - 1].translation()[0];
  });
  double rnea = time_ns([&](int i) {
    int k = i & 63;
    sink = sink + pinocchio::rnea(model, data, q[k], qd[k], qdd[k])[0];
  });
  double gravity = time_ns([&](int i) {
    sink = sink + pinocchio::computeGeneralizedGravity(model, data, q[i & 63])[0];
  });
  double crba = time_ns([&](int i) {
    sink = sink + pinocchio::crba(model, data, q[i & 63])(0, 0);
  });
  double aba = time_ns([&](int i) {
    int k = i & 63;
    sink = sink + pinocchio::aba(model, data, q[k], qd[k], tau)[0];
  });
  std::printf(
      "{\"fk_ns\": %.1f, \"rnea_ns\": %.1f, \"gravity_ns\": %.1f, \"crba_ns\": %.1f, "
      "\"aba_ns\": %.1f}\n",
      fk, rnea, gravity, crba, aba);
  return 0;
}
