// Pinocchio's side of scripts/bench_pinocchio.sh: times CRBA, RNEA and the frame Jacobian
// (FK + J) of one URDF chain the way Pinocchio's own benchmark/timings.cpp does (a set of
// random configurations, the algorithm called once per configuration in a batch, the batch
// mean), repeats the batch, and writes the median of the batch means together with the
// configurations and Pinocchio's results on them, so that the Rust side times the same
// algorithms on the same inputs and checks agreement.
//
// Usage: bench_pinocchio URDF TIP_FRAME CONFIGS BATCHES OUT.json [only]
//   only: "crba", "rnea" or "jacobian" runs just that algorithm BATCHES times over the
//   configurations and writes nothing (for callgrind instruction counts).
//
// Configurations: q uniform within the URDF position limits, qd and qdd uniform in [-1, 1]
// (rad/s, rad/s^2), from std::mt19937_64 seeded with 1.

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/multibody.hpp>
#include <pinocchio/parsers/urdf.hpp>

using Clock = std::chrono::steady_clock;

template<typename F>
static double median_ns(int batches, int configs, F && f)
{
  std::vector<double> means;
  for (int k = 0; k < configs; ++k) // warm-up
    f(k);
  for (int b = 0; b < batches; ++b)
  {
    auto t0 = Clock::now();
    for (int k = 0; k < configs; ++k)
      f(k);
    auto t1 = Clock::now();
    means.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count() / configs);
  }
  std::sort(means.begin(), means.end());
  return means[means.size() / 2];
}

static void write_vec(FILE * o, const Eigen::VectorXd & v)
{
  std::fprintf(o, "[");
  for (Eigen::Index i = 0; i < v.size(); ++i)
    std::fprintf(o, "%s%.17g", i ? "," : "", v[i]);
  std::fprintf(o, "]");
}

// Row-major nested array.
static void write_mat(FILE * o, const Eigen::MatrixXd & m)
{
  std::fprintf(o, "[");
  for (Eigen::Index r = 0; r < m.rows(); ++r)
  {
    std::fprintf(o, "%s", r ? "," : "");
    write_vec(o, m.row(r).transpose());
  }
  std::fprintf(o, "]");
}

int main(int argc, char ** argv)
{
  if (argc < 6)
  {
    std::fprintf(stderr, "usage: %s URDF TIP_FRAME CONFIGS BATCHES OUT.json [only]\n", argv[0]);
    return 2;
  }
  const std::string urdf = argv[1], tip = argv[2], out_path = argv[5];
  const int configs = std::atoi(argv[3]), batches = std::atoi(argv[4]);
  const std::string only = argc > 6 ? argv[6] : "";
  if (configs <= 0 || batches <= 0)
  {
    std::fprintf(stderr, "CONFIGS and BATCHES must be positive\n");
    return 2;
  }

  pinocchio::Model model;
  pinocchio::urdf::buildModel(urdf, model);
  model.gravity.linear(Eigen::Vector3d(0.0, 0.0, -9.81));
  pinocchio::Data data(model);
  if (!model.existFrame(tip))
  {
    std::fprintf(stderr, "no frame %s in %s\n", tip.c_str(), urdf.c_str());
    return 2;
  }
  const auto fid = model.getFrameId(tip);
  const int nv = model.nv;

  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<Eigen::VectorXd> qs(configs), qds(configs), qdds(configs);
  for (int k = 0; k < configs; ++k)
  {
    qs[k].resize(model.nq);
    qds[k].resize(nv);
    qdds[k].resize(nv);
    for (int i = 0; i < model.nq; ++i)
    {
      const double lo = model.lowerPositionLimit[i], hi = model.upperPositionLimit[i];
      qs[k][i] = lo + (hi - lo) * unit(rng);
    }
    for (int i = 0; i < nv; ++i)
      qds[k][i] = 2.0 * unit(rng) - 1.0;
    for (int i = 0; i < nv; ++i)
      qdds[k][i] = 2.0 * unit(rng) - 1.0;
  }

  pinocchio::Data::Matrix6x jac(6, nv);
  jac.setZero();
  double sink = 0.0;
  auto crba_local = [&](int k) {
    pinocchio::crba(model, data, qs[k], pinocchio::Convention::LOCAL);
    sink += data.M(0, nv - 1);
  };
  auto crba_world = [&](int k) {
    pinocchio::crba(model, data, qs[k], pinocchio::Convention::WORLD);
    sink += data.M(0, nv - 1);
  };
  auto rnea = [&](int k) {
    pinocchio::rnea(model, data, qs[k], qds[k], qdds[k]);
    sink += data.tau[0];
  };
  auto jacobian = [&](int k) {
    pinocchio::computeFrameJacobian(
      model, data, qs[k], fid, pinocchio::LOCAL_WORLD_ALIGNED, jac);
    sink += jac(0, 0) + data.oMf[fid].translation()[0];
  };

  if (!only.empty())
  {
    for (int b = 0; b < batches; ++b)
      for (int k = 0; k < configs; ++k)
      {
        if (only == "crba")
          crba_world(k);
        else if (only == "crba_local")
          crba_local(k);
        else if (only == "rnea")
          rnea(k);
        else if (only == "jacobian")
          jacobian(k);
        else
        {
          std::fprintf(stderr, "unknown algorithm %s\n", only.c_str());
          return 2;
        }
      }
    std::printf("%g\n", sink);
    return 0;
  }

  const double t_crba_local = median_ns(batches, configs, crba_local);
  const double t_crba_world = median_ns(batches, configs, crba_world);
  const double t_rnea = median_ns(batches, configs, rnea);
  const double t_jac = median_ns(batches, configs, jacobian);

  FILE * o = std::fopen(out_path.c_str(), "w");
  if (!o)
  {
    std::fprintf(stderr, "cannot write %s\n", out_path.c_str());
    return 1;
  }
  std::fprintf(o, "{\"pinocchio\":\"%s\",\"urdf\":\"%s\",\"tip\":\"%s\",", PINOCCHIO_VERSION,
               urdf.c_str(), tip.c_str());
  std::fprintf(o, "\"configs\":%d,\"batches\":%d,\"nv\":%d,", configs, batches, nv);
  std::fprintf(o, "\"crba_local_ns\":%.6g,\"crba_world_ns\":%.6g,", t_crba_local, t_crba_world);
  std::fprintf(o, "\"rnea_ns\":%.6g,\"frame_jacobian_ns\":%.6g,\"samples\":[", t_rnea, t_jac);
  for (int k = 0; k < configs; ++k)
  {
    pinocchio::crba(model, data, qs[k], pinocchio::Convention::WORLD);
    Eigen::MatrixXd m = data.M;
    m.triangularView<Eigen::StrictlyLower>() = m.transpose().triangularView<Eigen::StrictlyLower>();
    pinocchio::rnea(model, data, qs[k], qds[k], qdds[k]);
    Eigen::VectorXd tau = data.tau;
    pinocchio::computeFrameJacobian(model, data, qs[k], fid, pinocchio::LOCAL_WORLD_ALIGNED, jac);
    std::fprintf(o, "%s{\"q\":", k ? "," : "");
    write_vec(o, qs[k]);
    std::fprintf(o, ",\"qd\":");
    write_vec(o, qds[k]);
    std::fprintf(o, ",\"qdd\":");
    write_vec(o, qdds[k]);
    std::fprintf(o, ",\"mass_matrix\":");
    write_mat(o, m);
    std::fprintf(o, ",\"tau\":");
    write_vec(o, tau);
    std::fprintf(o, ",\"position\":");
    write_vec(o, data.oMf[fid].translation());
    std::fprintf(o, ",\"jacobian\":");
    write_mat(o, jac);
    std::fprintf(o, "}");
  }
  std::fprintf(o, "],\"sink\":%.17g}\n", sink);
  std::fclose(o);
  std::printf(
    "pinocchio %s: crba %.1f ns (LOCAL) %.1f ns (WORLD), rnea %.1f ns, frame jacobian %.1f ns\n",
    PINOCCHIO_VERSION, t_crba_local, t_crba_world, t_rnea, t_jac);
  return 0;
}
