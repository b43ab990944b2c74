// Pinocchio 4.1 reference bench for mechlab's two reference arms.
//
// Builds Puma 560 (standard DH, shared/puma560.md) and Franka Panda (modified
// DH, shared/panda.md) programmatically with Model::addJoint /
// appendBodyToJoint, parameter for parameter the same as
// mechanics::chain::builtins::{puma560, panda}, then
//   --dump      prints JSON (q, qd, qdd, M, rnea tau, aba qdd, hand pose and
//               hand Jacobian) at the benches' fixed state, for check_equivalence.py;
//   (default)   times rnea, crba, aba, fk, jacobian (ns per call).
//
// Header-only use of Pinocchio (no PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION),
// so every algorithm is compiled here with -O3 -march=native, like a user's
// own code; nothing from libpinocchio_*.so is linked (its Eigen alignment
// would not match AVX-512 code).
//
// Model-building convention (both arms): the Pinocchio joint frame of joint i
// is mechlab's Σ_{i-1}·Rz(q_i) (standard DH) or Σ_i itself (modified DH).
//   standard DH: Σ_i = Σ_{i-1} Rz(q_i) F_i, F_i = Tz(d_i) Tx(a_i) Rx(α_i):
//     joint i placement (in joint i-1 frame) = F_{i-1} (F_0 = I), body i
//     inertia (given in Σ_i) placed by F_i, hand frame = F_6 · tool.
//   modified DH: Σ_i = Σ_{i-1} Rx(α_{i-1}) Tx(a_{i-1}) Tz(d_i) Rz(q_i):
//     joint i placement = Rx(α_{i-1}) Tx(a_{i-1}) Tz(d_i), inertia as given,
//     hand frame = tool.
// Gravity (0, 0, -9.81) (Pinocchio's default equals mechlab's).

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <string>
#include <vector>

#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/cholesky.hpp>

using namespace pinocchio;
typedef Eigen::Matrix3d M3;
typedef Eigen::Vector3d V3;

static SE3 rotx(double a) { return SE3(Eigen::AngleAxisd(a, V3::UnitX()).toRotationMatrix(), V3::Zero()); }
static SE3 trans(double x, double y, double z) { return SE3(M3::Identity(), V3(x, y, z)); }

struct Arm {
  std::string name;
  Model model;
  FrameIndex hand;
  std::vector<double> lo, hi;
  Eigen::VectorXd qnamed;  // PUMA560_QN / PANDA_QR (the kinematics benches' q)
};

// ---------------------------------------------------------------- Puma 560
static Arm make_puma() {
  const double dh[6][3] = {  // d, a, alpha
      {0.6718299999999999, 0.0, 1.5707963267948966}, {0.0, 0.4318, 0.0},
      {0.15005, 0.0203, -1.5707963267948966},        {0.4318, 0.0, 1.5707963267948966},
      {0.0, 0.0, -1.5707963267948966},               {0.0, 0.0, 0.0}};
  const double lim[6][2] = {{-2.792526803190927, 2.792526803190927},   {-0.7853981633974483, 3.9269908169872414},
                            {-3.9269908169872414, 0.7853981633974483}, {-1.9198621771937625, 2.9670597283903604},
                            {-1.7453292519943295, 1.7453292519943295}, {-4.642575810304916, 4.642575810304916}};
  // m, r, (Ixx, Iyy, Izz) in Σ_i about the COM
  const double in[6][7] = {{0.0, 0.0, 0.0, 0.0, 0.0, 0.35, 0.0},
                           {17.4, -0.3638, 0.006, 0.2275, 0.13, 0.524, 0.539},
                           {4.8, -0.0203, -0.0141, 0.07, 0.066, 0.086, 0.0125},
                           {0.82, 0.0, 0.019, 0.0, 0.0018, 0.0013, 0.0018},
                           {0.34, 0.0, 0.0, 0.0, 0.0003, 0.0004, 0.0003},
                           {0.09, 0.0, 0.0, 0.032, 0.00015, 0.00015, 4e-05}};
  Arm arm;
  arm.name = "puma560";
  Model &m = arm.model;
  JointIndex parent = 0;
  FrameIndex parent_frame = 0;
  SE3 prevF = SE3::Identity();
  for (int i = 0; i < 6; ++i) {
    const SE3 F = trans(0, 0, dh[i][0]) * trans(dh[i][1], 0, 0) * rotx(dh[i][2]);
    JointIndex j = m.addJoint(parent, JointModelRZ(), prevF, "q" + std::to_string(i + 1));
    m.lowerPositionLimit[i] = lim[i][0];
    m.upperPositionLimit[i] = lim[i][1];
    M3 I = V3(in[i][4], in[i][5], in[i][6]).asDiagonal();
    Inertia Y(in[i][0], V3(in[i][1], in[i][2], in[i][3]), I);  // in Σ_i
    m.appendBodyToJoint(j, F.act(Y), SE3::Identity());
    const FrameIndex jf = m.addJointFrame(j, (int)parent_frame);
    parent_frame = m.addFrame(Frame("link" + std::to_string(i + 1), j, jf, F, BODY));
    arm.lo.push_back(lim[i][0]);
    arm.hi.push_back(lim[i][1]);
    parent = j;
    prevF = F;
  }
  arm.hand = m.addFrame(Frame("hand", parent, parent_frame, prevF /* F_6 · tool(=I) */, OP_FRAME));
  arm.qnamed.resize(6);
  arm.qnamed << 0.0, M_PI / 4, -M_PI, 0.0, M_PI / 4, 0.0;
  return arm;
}

// ---------------------------------------------------------------- Panda
static Arm make_panda() {
  const double mdh[7][3] = {  // a_{i-1}, alpha_{i-1}, d_i
      {0.0, 0.0, 0.333},     {0.0, -1.5707963267948966, 0.0},     {0.0, 1.5707963267948966, 0.316},
      {0.0825, 1.5707963267948966, 0.0}, {-0.0825, -1.5707963267948966, 0.384},
      {0.0, 1.5707963267948966, 0.0},    {0.088, 1.5707963267948966, 0.107}};
  const double lim[7][2] = {{-2.8973, 2.8973}, {-1.7628, 1.7628},   {-2.8973, 2.8973}, {-3.0718, -0.0698},
                            {-2.8973, 2.8973}, {-0.0175, 3.7525}, {-2.8973, 2.8973}};
  const double mass[7] = {4.970684, 0.646926, 3.228604, 3.587895, 1.225946, 1.666555, 0.735522};
  const double com[7][3] = {{0.003875, 0.002081, 0.0},       {-0.003141, -0.02872, 0.003495}, {0.027518, 0.039252, -0.066502},
                            {-0.05317, 0.104419, 0.027454},  {-0.011953, 0.041065, -0.038437}, {0.060149, -0.014117, -0.010517},
                            {0.010517, -0.004252, -0.045403}};
  const double I[7][9] = {
      {0.70337, -0.000139, 0.006772, -0.000139, 0.70661, 0.019169, 0.006772, 0.019169, 0.009117},
      {0.007962, -0.003925, 0.010254, -0.003925, 0.02811, 0.000704, 0.010254, 0.000704, 0.025995},
      {0.037242, -0.004761, -0.011396, -0.004761, 0.036155, -0.012805, -0.011396, -0.012805, 0.01083},
      {0.025853, 0.007796, -0.001332, 0.007796, 0.019552, 0.008641, -0.001332, 0.008641, 0.028323},
      {0.035549, -0.002117, -0.004037, -0.002117, 0.029474, 0.000229, -0.004037, 0.000229, 0.008627},
      {0.001964, 0.000109, -0.001158, 0.000109, 0.004354, 0.000341, -0.001158, 0.000341, 0.005433},
      {0.012516, -0.000428, -0.001196, -0.000428, 0.010027, -0.000741, -0.001196, -0.000741, 0.004815}};
  Arm arm;
  arm.name = "panda";
  Model &m = arm.model;
  JointIndex parent = 0;
  FrameIndex parent_frame = 0;
  for (int i = 0; i < 7; ++i) {
    const SE3 P = rotx(mdh[i][1]) * trans(mdh[i][0], 0, 0) * trans(0, 0, mdh[i][2]);
    JointIndex j = m.addJoint(parent, JointModelRZ(), P, "q" + std::to_string(i + 1));
    m.lowerPositionLimit[i] = lim[i][0];
    m.upperPositionLimit[i] = lim[i][1];
    M3 Ic;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) Ic(r, c) = I[i][3 * r + c];
    m.appendBodyToJoint(j, Inertia(mass[i], V3(com[i][0], com[i][1], com[i][2]), Ic), SE3::Identity());
    const FrameIndex jf = m.addJointFrame(j, (int)parent_frame);
    parent_frame = m.addFrame(Frame("link" + std::to_string(i + 1), j, jf, SE3::Identity(), BODY));
    arm.lo.push_back(lim[i][0]);
    arm.hi.push_back(lim[i][1]);
    parent = j;
  }
  M3 Rt;
  Rt << 0.7071067811865476, 0.7071067811865475, 0.0, -0.7071067811865475, 0.7071067811865476, 0.0, 0.0, 0.0, 1.0;
  arm.hand = m.addFrame(Frame("hand", parent, parent_frame, SE3(Rt, V3(0, 0, 0.10300000000000001)), OP_FRAME));
  arm.qnamed.resize(7);
  arm.qnamed << 0.0, -0.3, 0.0, -2.2, 0.0, 2.0, M_PI / 4;
  return arm;
}

// The benches' fixed pseudo-random state (xorshift64 of mechanics/benches/dynamics.rs).
static void state(const Arm &arm, Eigen::VectorXd &q, Eigen::VectorXd &qd, Eigen::VectorXd &qdd) {
  uint64_t s = 0x2545F4914F6CDD1DULL;
  auto u = [&s]() {
    s ^= s << 13;
    s ^= s >> 7;
    s ^= s << 17;
    return (double)(s >> 11) / (double)(1ULL << 53);
  };
  const int n = (int)arm.lo.size();
  q.resize(n);
  qd.resize(n);
  qdd.resize(n);
  for (int i = 0; i < n; ++i) q[i] = arm.lo[i] + (arm.hi[i] - arm.lo[i]) * u();
  for (int i = 0; i < n; ++i) qd[i] = 2.0 * u() - 1.0;
  for (int i = 0; i < n; ++i) qdd[i] = 2.0 * u() - 1.0;
}

template <class T> static inline void escape(T &x) { asm volatile("" : : "g"(&x) : "memory"); }

static double thread_cpu_ns() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e9 + ts.tv_nsec;
}

struct Samples {
  std::vector<double> wall, cpu;  // ns per call, one entry per sample, sorted
};

// ns per call: `reps` samples of `iters` calls each, wall clock (steady_clock,
// what criterion measures) and this thread's CPU time (excludes the time the
// 2-core machine gave to other processes while this one was preempted).
template <class F> static Samples timeit(F f, int iters, int reps) {
  for (int i = 0; i < iters / 4 + 1; ++i) f();  // warm-up
  Samples out;
  for (int r = 0; r < reps; ++r) {
    const double c0 = thread_cpu_ns();
    auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < iters; ++i) f();
    auto t1 = std::chrono::steady_clock::now();
    const double c1 = thread_cpu_ns();
    out.wall.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count() / iters);
    out.cpu.push_back((c1 - c0) / iters);
  }
  std::sort(out.wall.begin(), out.wall.end());
  std::sort(out.cpu.begin(), out.cpu.end());
  return out;
}

static double median(const std::vector<double> &s) {
  const size_t n = s.size();
  return n % 2 ? s[n / 2] : 0.5 * (s[n / 2 - 1] + s[n / 2]);
}

static void report(const std::string &id, const Samples &s) {
  std::printf("%-36s wall median %8.1f ns [min %8.1f, max %8.1f]   cpu median %8.1f ns [min %8.1f]  (%zu samples)\n",
              id.c_str(), median(s.wall), s.wall.front(), s.wall.back(), median(s.cpu), s.cpu.front(), s.wall.size());
  std::fflush(stdout);
}

// Pinocchio's crba fills the upper triangle only; mirror it (plain loop: an
// Eigen triangularView assignment from the transpose of itself goes through
// a temporary).
static inline void symmetrize(Eigen::MatrixXd &M) {
  const Eigen::Index n = M.rows();
  for (Eigen::Index c = 0; c < n; ++c)
    for (Eigen::Index r = c + 1; r < n; ++r) M(r, c) = M(c, r);
}

static void print_vec(const char *key, const Eigen::VectorXd &v, bool comma = true) {
  std::printf("\"%s\": [", key);
  for (int i = 0; i < v.size(); ++i) std::printf("%s%.17g", i ? ", " : "", v[i]);
  std::printf("]%s\n", comma ? "," : "");
}
static void print_mat(const char *key, const Eigen::MatrixXd &m, bool comma = true) {
  std::printf("\"%s\": [", key);
  for (int r = 0; r < m.rows(); ++r) {
    std::printf("%s[", r ? ", " : "");
    for (int c = 0; c < m.cols(); ++c) std::printf("%s%.17g", c ? ", " : "", m(r, c));
    std::printf("]");
  }
  std::printf("]%s\n", comma ? "," : "");
}

static void dump(const Arm &arm, bool last) {
  const Model &m = arm.model;
  Data d(m);
  Eigen::VectorXd q, qd, qdd;
  state(arm, q, qd, qdd);
  std::printf("\"%s\": {\n", arm.name.c_str());
  print_vec("q", q);
  print_vec("qd", qd);
  print_vec("qdd", qdd);
  Eigen::MatrixXd M = crba(m, d, q);
  symmetrize(M);
  print_mat("inertia", M);
  Eigen::VectorXd tau = rnea(m, d, q, qd, qdd);
  print_vec("rne", tau);
  print_vec("gravity", computeGeneralizedGravity(m, d, q));
  // fd for tau' = rnea(q, qd, qdd) + (1, -1, ...) so that qdd is not just echoed
  Eigen::VectorXd tau2 = tau;
  for (int i = 0; i < tau2.size(); ++i) tau2[i] += (i % 2 ? -1.0 : 1.0);
  print_vec("fd_tau", tau2);
  print_vec("fd", aba(m, d, q, qd, tau2));
  // kinematics at the named configuration
  const Eigen::VectorXd &qn = arm.qnamed;
  print_vec("qnamed", qn);
  forwardKinematics(m, d, qn);
  updateFramePlacement(m, d, arm.hand);
  print_mat("fk", d.oMf[arm.hand].toHomogeneousMatrix());
  Data::Matrix6x J(6, m.nv);
  J.setZero();
  computeFrameJacobian(m, d, qn, arm.hand, LOCAL_WORLD_ALIGNED, J);
  print_mat("jacobian", J, false);
  std::printf("}%s\n", last ? "" : ",");
}

static void bench(const Arm &arm, int reps, double scale) {
  const Model &m = arm.model;
  Data d(m);
  Eigen::VectorXd q, qd, qdd;
  state(arm, q, qd, qdd);
  const std::string &nm = arm.name;
  const int it = std::max(1000, (int)(200000 * scale));
  report("rnea/" + nm, timeit([&] { rnea(m, d, q, qd, qdd); escape(d.tau); }, it, reps));
  report("crba/" + nm + " (upper tri, LOCAL)", timeit([&] { crba(m, d, q); escape(d.M); }, it, reps));
  report("crba/" + nm + " (WORLD conv.)", timeit([&] { crba(m, d, q, Convention::WORLD); escape(d.M); }, it, reps));
  report("crba/" + nm + " +symmetrize", timeit([&] {
           crba(m, d, q);
           symmetrize(d.M);
           escape(d.M);
         }, it, reps));
  const Eigen::VectorXd tau = rnea(m, d, q, qd, qdd);
  report("aba/" + nm + " (LOCAL)", timeit([&] { aba(m, d, q, qd, tau); escape(d.ddq); }, it, reps));
  report("aba/" + nm + " (WORLD conv.)", timeit([&] { aba(m, d, q, qd, tau, Convention::WORLD); escape(d.ddq); }, it, reps));
  // M^-1 (tau - b) by crba + nonLinearEffects + Pinocchio's sparse Cholesky (the minv_cholesky analogue)
  Eigen::VectorXd qddo(m.nv);
  report("minv_cholesky/" + nm, timeit([&] {
           crba(m, d, q);
           nonLinearEffects(m, d, q, qd);
           cholesky::decompose(m, d);
           qddo = tau - d.nle;
           cholesky::solve(m, d, qddo);
           escape(qddo);
         }, it, reps));
  const Eigen::VectorXd &qn = arm.qnamed;
  report("fk/" + nm + " (fwdKin+hand frame)", timeit([&] {
           forwardKinematics(m, d, qn);
           updateFramePlacement(m, d, arm.hand);
           escape(d.oMf[arm.hand]);
         }, it, reps));
  report("fk_all/" + nm + " (fwdKin+all frames)", timeit([&] {
           forwardKinematics(m, d, qn);
           updateFramePlacements(m, d);
           escape(d.oMf);
         }, it, reps));
  Data::Matrix6x J(6, m.nv);
  J.setZero();
  report("jacobian/" + nm + " (computeFrameJac)", timeit([&] {
           computeFrameJacobian(m, d, qn, arm.hand, LOCAL_WORLD_ALIGNED, J);
           escape(J);
         }, it, reps));
  report("jacobian/" + nm + " (cJJ+getFrameJac)", timeit([&] {
           computeJointJacobians(m, d, qn);
           updateFramePlacement(m, d, arm.hand);
           getFrameJacobian(m, d, arm.hand, LOCAL_WORLD_ALIGNED, J);
           escape(J);
         }, it, reps));
  Data::Matrix6x Jj(6, m.nv);
  Jj.setZero();
  report("jacobian/" + nm + " (cJJ+getJointJac)", timeit([&] {
           computeJointJacobians(m, d, qn);
           getJointJacobian(m, d, (JointIndex)m.njoints - 1, LOCAL_WORLD_ALIGNED, Jj);
           escape(Jj);
         }, it, reps));
}

int main(int argc, char **argv) {
  bool dump_mode = false;
  int reps = 15;
  double scale = 1.0;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--dump")) dump_mode = true;
    else if (!std::strcmp(argv[i], "--reps") && i + 1 < argc) reps = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--scale") && i + 1 < argc) scale = std::atof(argv[++i]);
  }
  Arm arms[2] = {make_puma(), make_panda()};
  if (dump_mode) {
    std::printf("{\n");
    dump(arms[0], false);
    dump(arms[1], true);
    std::printf("}\n");
    return 0;
  }
  std::printf("Pinocchio %s, Eigen %d.%d.%d, %d samples per id\n", PINOCCHIO_VERSION, EIGEN_WORLD_VERSION,
              EIGEN_MAJOR_VERSION, EIGEN_MINOR_VERSION, reps);
  for (auto &a : arms) bench(a, reps, scale);
  return 0;
}
