// Per-call time of Pinocchio's computeRNEADerivatives / computeABADerivatives and of modelgen's
// generated C derivative kernels (tau_derivatives, forward_dynamics_derivatives), each in a compiled
// loop over the same random states. Written for benchmarks/bench_derivatives.py; the model file
// format is pin_bench.cpp's, except that each kernel line lists its outputs:
//   nkernels; per kernel: name nin arg... nout outsize...   (arg in q qd qdd tau p; tau = qdd values)
// Output: one line per timing "name ns_per_call", then "check_dtau_dq max_abs_diff" and
// "check_dqdd_dq max_abs_diff" (our first outputs vs Pinocchio's at state 0, perm = identity).
#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/rnea-derivatives.hpp>
#include <pinocchio/algorithm/aba-derivatives.hpp>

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

typedef void (*K6)(const double *, const double *, const double *, const double *, double *, double *);
typedef void (*K7)(const double *, const double *, const double *, const double *, double *, double *, double *);

int main(int argc, char **argv)
{
    if (argc != 4) { std::cerr << "usage: pin_deriv_bench MODEL.txt KERNELS.so PREFIX\n"; return 2; }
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
    (void)fid;
    std::printf("pin_computeRNEADerivatives %.1f\n", time_ns([&](int s) { computeRNEADerivatives(model, data, Q[s], V[s], A[s]); sink += data.dtau_dq(0, 0); }, ns));
    std::printf("pin_computeABADerivatives %.1f\n", time_ns([&](int s) { computeABADerivatives(model, data, Q[s], V[s], A[s]); sink += data.ddq_dq(0, 0); }, ns));  // A as torques

    void *lib = dlopen(argv[2], RTLD_NOW);
    if (!lib) { std::cerr << dlerror() << "\n"; return 2; }
    int nk; in >> nk;
    for (int k = 0; k < nk; ++k) {
        std::string name; int nin, nout;
        in >> name >> nin;
        std::vector<std::string> args(nin);
        for (auto &a : args) in >> a;
        in >> nout;
        std::vector<Vec> outs(nout);
        for (auto &o : outs) { int sz; in >> sz; o.resize(sz); }
        void *sym = dlsym(lib, (std::string(argv[3]) + "_" + name).c_str());
        if (!sym) { std::cerr << "missing kernel " << name << "\n"; return 2; }
        auto ptr = [&](const std::string &a, int s) -> const double * {
            if (a == "q") return q[s].data();
            if (a == "qd") return qd[s].data();
            if (a == "qdd" || a == "tau") return qdd[s].data();  // tau: same values as Pinocchio's aba gets
            return P.data();
        };
        std::vector<std::vector<const double *>> A_(ns, std::vector<const double *>(nin));
        for (int s = 0; s < ns; ++s)
            for (int j = 0; j < nin; ++j) A_[s][j] = ptr(args[j], s);
        std::vector<double *> o(nout);
        for (int j = 0; j < nout; ++j) o[j] = outs[j].data();
        std::function<void(int)> body;
        if (nin == 4 && nout == 2) body = [&, sym](int s) { const double *const *a = A_[s].data(); ((K6)sym)(a[0], a[1], a[2], a[3], o[0], o[1]); sink += o[0][0]; };
        else if (nin == 4 && nout == 3) body = [&, sym](int s) { const double *const *a = A_[s].data(); ((K7)sym)(a[0], a[1], a[2], a[3], o[0], o[1], o[2]); sink += o[0][0]; };
        else { std::cerr << "kernel " << name << ": " << nin << " inputs, " << nout << " outputs unsupported\n"; return 2; }
        std::printf("c_%s %.1f\n", name.c_str(), time_ns(body, ns));
        // sanity check at state 0 against Pinocchio (same joint order): first output vs dtau_dq / ddq_dq
        body(0);
        bool fd = nout == 3;
        if (fd) computeABADerivatives(model, data, Q[0], V[0], A[0]);
        else computeRNEADerivatives(model, data, Q[0], V[0], A[0]);
        double err = 0.0;
        for (int j = 0; j < 2; ++j) {
            const Eigen::MatrixXd &ref = fd ? (j ? data.ddq_dv : data.ddq_dq) : (j ? data.dtau_dv : data.dtau_dq);
            for (int r = 0; r < nv; ++r)
                for (int c = 0; c < nv; ++c) err = std::max(err, std::abs(outs[j][r * nv + c] - ref(r, c)));
        }
        std::printf("check_%s %.3e\n", name.c_str(), err);
    }
    std::fprintf(stderr, "sink %g\n", sink);
    return 0;
}
