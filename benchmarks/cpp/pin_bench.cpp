// Per-call time of Pinocchio's compiled algorithms and of modelgen's generated C kernels, each
// in a compiled loop over the same random states. Written for benchmarks/bench_c_vs_pinocchio.py,
// which exports the model (joint placements, inertias, frame), the states and the kernel list.
//
// usage: pin_bench MODEL.txt KERNELS.so PREFIX
// MODEL.txt (whitespace-separated):
//   nq nv njoints gx gy gz
//   per joint: parent type(RX|RY|RZ|PX|PY|PZ|RU|PU) ax ay az R(9, row-major) p(3) mass com(3)
//              Ixx Ixy Iyy Ixz Iyz Izz armature
//   frame: parent_joint R(9) p(3)
//   np p(np)
//   nstates; per state: q_pin(nq) v(nv) a(nv) q(n) qd(n) qdd(n)   (ours in our order, n = nv)
//   nkernels; per kernel: name nin arg... outsize    (arg in q qd qdd p; qdr = qd, qddr = qdd)
// Output: one line per timing "name ns_per_call", then "check_M max_abs_diff".
#include <pinocchio/multibody.hpp>  // Pinocchio 4 layout (model and data)
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/regressor.hpp>

#include <dlfcn.h>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <functional>
#include <iostream>
#include <string>
#include <vector>

using namespace pinocchio;
typedef std::vector<double> Vec;

static double time_ns(const std::function<void(int)> &body, int nstates)
{
    // min over 5 runs of the mean per-call time of a loop sized to take ~40 ms
    long reps = 64;
    for (;;) {
        auto t0 = std::chrono::steady_clock::now();
        for (long i = 0; i < reps; ++i) body(int(i % nstates));
        double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        if (dt > 0.04) break;
        reps *= 2;
    }
    double best = 1e300;
    for (int r = 0; r < 5; ++r) {
        auto t0 = std::chrono::steady_clock::now();
        for (long i = 0; i < reps; ++i) body(int(i % nstates));
        double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        best = std::min(best, dt / reps * 1e9);
    }
    return best;
}

typedef void (*K1)(const double *, double *);
typedef void (*K2)(const double *, const double *, double *);
typedef void (*K3)(const double *, const double *, const double *, double *);
typedef void (*K4)(const double *, const double *, const double *, const double *, double *);
typedef void (*K5)(const double *, const double *, const double *, const double *, const double *, double *);

int main(int argc, char **argv)
{
    if (argc != 4) { std::cerr << "usage: pin_bench MODEL.txt KERNELS.so PREFIX\n"; return 2; }
    std::ifstream in(argv[1]);
    int nq, nv, nj;
    double g[3];
    in >> nq >> nv >> nj >> g[0] >> g[1] >> g[2];
    Model model;
    model.gravity.linear() << g[0], g[1], g[2];
    for (int j = 0; j < nj; ++j) {
        int parent; std::string type; double ax[3], R[9], p[3], m, c[3], I[6], arm;
        in >> parent >> type >> ax[0] >> ax[1] >> ax[2];
        for (double &x : R) in >> x;
        for (double &x : p) in >> x;
        in >> m >> c[0] >> c[1] >> c[2];
        for (double &x : I) in >> x;
        in >> arm;
        Eigen::Matrix3d Rm; Rm << R[0], R[1], R[2], R[3], R[4], R[5], R[6], R[7], R[8];
        SE3 X(Rm, Eigen::Vector3d(p[0], p[1], p[2]));
        Eigen::Vector3d axis(ax[0], ax[1], ax[2]);
        JointIndex id;
        std::string name = "j" + std::to_string(j + 1);
        if (type == "RX") id = model.addJoint(parent, JointModelRX(), X, name);
        else if (type == "RY") id = model.addJoint(parent, JointModelRY(), X, name);
        else if (type == "RZ") id = model.addJoint(parent, JointModelRZ(), X, name);
        else if (type == "PX") id = model.addJoint(parent, JointModelPX(), X, name);
        else if (type == "PY") id = model.addJoint(parent, JointModelPY(), X, name);
        else if (type == "PZ") id = model.addJoint(parent, JointModelPZ(), X, name);
        else if (type == "RU") id = model.addJoint(parent, JointModelRevoluteUnaligned(axis), X, name);
        else if (type == "PU") id = model.addJoint(parent, JointModelPrismaticUnaligned(axis), X, name);
        else { std::cerr << "unknown joint type " << type << "\n"; return 2; }
        Eigen::Matrix3d Ic; Ic << I[0], I[1], I[3], I[1], I[2], I[4], I[3], I[4], I[5];
        model.appendBodyToJoint(id, Inertia(m, Eigen::Vector3d(c[0], c[1], c[2]), Ic), SE3::Identity());
        model.armature[model.joints[id].idx_v()] = arm;
    }
    int fparent; double R[9], p[3];
    in >> fparent;
    for (double &x : R) in >> x;
    for (double &x : p) in >> x;
    Eigen::Matrix3d Rm; Rm << R[0], R[1], R[2], R[3], R[4], R[5], R[6], R[7], R[8];
    FrameIndex fid = model.addFrame(Frame("tip", fparent, SE3(Rm, Eigen::Vector3d(p[0], p[1], p[2])), OP_FRAME));
    int np_; in >> np_;
    Vec P(np_);
    for (double &x : P) in >> x;
    int ns; in >> ns;
    std::vector<Eigen::VectorXd> Q(ns, Eigen::VectorXd(nq)), V(ns, Eigen::VectorXd(nv)), A(ns, Eigen::VectorXd(nv));
    std::vector<Vec> q(ns, Vec(nv)), qd(ns, Vec(nv)), qdd(ns, Vec(nv));
    for (int s = 0; s < ns; ++s) {
        for (int i = 0; i < nq; ++i) in >> Q[s][i];
        for (int i = 0; i < nv; ++i) in >> V[s][i];
        for (int i = 0; i < nv; ++i) in >> A[s][i];
        for (double &x : q[s]) in >> x;
        for (double &x : qd[s]) in >> x;
        for (double &x : qdd[s]) in >> x;
    }
    Data data(model);
    double sink = 0.0;
    Data::Matrix6x J(6, nv); J.setZero();
    std::printf("pin_crba %.1f\n", time_ns([&](int s) { crba(model, data, Q[s]); sink += data.M(0, 0); }, ns));
    std::printf("pin_computeCoriolisMatrix %.1f\n", time_ns([&](int s) { computeCoriolisMatrix(model, data, Q[s], V[s]); sink += data.C(0, 0); }, ns));
    std::printf("pin_computeGeneralizedGravity %.1f\n", time_ns([&](int s) { computeGeneralizedGravity(model, data, Q[s]); sink += data.g[0]; }, ns));
    std::printf("pin_rnea %.1f\n", time_ns([&](int s) { rnea(model, data, Q[s], V[s], A[s]); sink += data.tau[0]; }, ns));
    std::printf("pin_aba %.1f\n", time_ns([&](int s) { aba(model, data, Q[s], V[s], A[s]); sink += data.ddq[0]; }, ns));  // A as torques
    std::printf("pin_computeJointTorqueRegressor %.1f\n", time_ns([&](int s) { computeJointTorqueRegressor(model, data, Q[s], V[s], A[s]); sink += data.jointTorqueRegressor(0, 0); }, ns));
    std::printf("pin_computeFrameJacobian %.1f\n", time_ns([&](int s) { computeFrameJacobian(model, data, Q[s], fid, LOCAL_WORLD_ALIGNED, J); sink += J(0, 0); }, ns));

    void *lib = dlopen(argv[2], RTLD_NOW);
    if (!lib) { std::cerr << dlerror() << "\n"; return 2; }
    int nk; in >> nk;
    for (int k = 0; k < nk; ++k) {
        std::string name; int nin, outsize;
        in >> name >> nin;
        std::vector<std::string> args(nin);
        for (auto &a : args) in >> a;
        in >> outsize;
        void *sym = dlsym(lib, (std::string(argv[3]) + "_" + name).c_str());
        if (!sym) { std::cerr << "missing kernel " << name << "\n"; return 2; }
        Vec out(outsize);
        auto ptr = [&](const std::string &a, int s) -> const double * {
            if (a == "q") return q[s].data();
            if (a == "qd" || a == "qdr") return qd[s].data();  // Slotine-Li Yd with qdr = qd, qddr = qdd
            if (a == "qdd" || a == "qddr" || a == "tau") return qdd[s].data();  // tau: same values as Pinocchio's aba gets
            return P.data();
        };
        // argument pointers resolved once per state, outside the timed loop (Pinocchio's calls
        // index their state vectors directly; name lookups must not be timed on our side only)
        std::vector<std::vector<const double *>> A_(ns, std::vector<const double *>(nin));
        for (int s = 0; s < ns; ++s)
            for (int j = 0; j < nin; ++j) A_[s][j] = ptr(args[j], s);
        std::function<void(int)> body;
        double *o = out.data();
        if (nin == 1) body = [&, sym, o](int s) { const double *const *a = A_[s].data(); ((K1)sym)(a[0], o); sink += o[0]; };
        else if (nin == 2) body = [&, sym, o](int s) { const double *const *a = A_[s].data(); ((K2)sym)(a[0], a[1], o); sink += o[0]; };
        else if (nin == 3) body = [&, sym, o](int s) { const double *const *a = A_[s].data(); ((K3)sym)(a[0], a[1], a[2], o); sink += o[0]; };
        else if (nin == 4) body = [&, sym, o](int s) { const double *const *a = A_[s].data(); ((K4)sym)(a[0], a[1], a[2], a[3], o); sink += o[0]; };
        else if (nin == 5) body = [&, sym, o](int s) { const double *const *a = A_[s].data(); ((K5)sym)(a[0], a[1], a[2], a[3], a[4], o); sink += o[0]; };
        else { std::cerr << "kernel " << name << ": " << nin << " inputs unsupported\n"; return 2; }
        std::printf("c_%s %.1f\n", name.c_str(), time_ns(body, ns));
    }
    // sanity check: our M against crba (upper triangle) at state 0, same joint order (perm = identity)
    void *msym = dlsym(lib, (std::string(argv[3]) + "_M").c_str());
    Vec Mo(nv * nv);
    ((K2)msym)(q[0].data(), P.data(), Mo.data());
    crba(model, data, Q[0]);
    double err = 0.0;
    for (int i = 0; i < nv; ++i)
        for (int j = i; j < nv; ++j) err = std::max(err, std::abs(Mo[i * nv + j] - data.M(i, j)));
    std::printf("check_M %.3e\n", err);
    std::fprintf(stderr, "sink %g\n", sink);
    return 0;
}
