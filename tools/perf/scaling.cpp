// How the cost grows with the problem (issue 5): condensing time and solve time for
// N_P in {30, 60, 120, 240} x N_C in {5, 10, 20}, both solvers.
//
// For each size a closed-loop run of the linear model (section V's profile: button 1-6 s, +500 N
// on the cart from 9 s, 15 s, one solve per 24 ms) with the active-set MPC of that size gives the
// states; they are replayed in order through a fresh condenser + solver (warm start as in
// Mpc::step: the previous sequence shifted), each solve timed with steady_clock. The active-set
// solver sees every state five times over (five passes, fresh solver each); Ipopt, 1000x slower,
// sees every 25th state once (25 solves, warm-started from the previous one of those). Condensing
// is timed as a whole MpcCondenser construction, repeated.
//
// Usage: perf_scaling [--csv scaling.csv] (--help, --version). Prints a Markdown section on stdout.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "control/active_set_qp_solver.hpp"
#include "control/ipopt_qp_solver.hpp"
#include "control/mpc.hpp"
#include "control/mpc_condenser.hpp"
#include "daemon/app/run_command_line.hpp"
#include "tools/perf/quantiles.hpp"

namespace {

using namespace antisway;
using namespace antisway::control;
using Clock = std::chrono::steady_clock;

double since_us(Clock::time_point t0) {
  return std::chrono::duration<double, std::micro>(Clock::now() - t0).count();
}

struct Input {
  State x;
  double reference_mps;
};

std::vector<Input> closed_loop_inputs(const MpcConfig& c) {
  Mpc mpc(c);
  const DiscreteModel m = discretize_zoh(continuous_model(c.model), c.period_s);
  std::vector<Input> out;
  State x = State::Zero();
  for (int k = 0; k * c.period_s < 15.0; ++k) {
    const double t = k * c.period_s;
    const double w = (t >= 1.0 && t < 6.0) ? 1.0 : 0.0;
    const double disturbance_n = t >= 9.0 ? 500.0 : 0.0;
    out.push_back({x, w});
    MpcPlan plan;
    mpc.step(x, w, plan);
    x = m.Ad * x + m.Bd * (plan.force_n + disturbance_n);
  }
  return out;
}

MpcCondenser condense(const MpcConfig& c) {
  return MpcCondenser(discretize_zoh(continuous_model(c.model), c.period_s),
                      OcpSettings{c.prediction_horizon, c.control_horizon, c.weight_sway_rate,
                                  c.weight_force, c.weight_sway_angle},
                      c.limits);
}

struct Timing {
  std::vector<double> us;
  std::vector<double> iterations;
  int not_optimal = 0;
};

// Replays `inputs` (every `stride`-th) through `solver`, warm-starting like Mpc::step.
template <typename Solver>
void replay(const MpcCondenser& condenser, Solver& solver, const std::vector<Input>& inputs,
            std::size_t stride, Timing& t) {
  const int n = condenser.num_variables(), m = condenser.num_general_constraints();
  Eigen::VectorXd g(n), lbA(m), ubA(m), z = Eigen::VectorXd::Zero(n);
  const QpStructure& qp = condenser.structure();
  for (std::size_t k = 0; k < inputs.size(); k += stride) {
    condenser.update(inputs[k].x, inputs[k].reference_mps, g, lbA, ubA);
    for (int i = 0; i + 1 < n; ++i) z[i] = z[i + 1];
    z = z.cwiseMax(qp.lb).cwiseMin(qp.ub);
    int iterations = 0;
    const auto t0 = Clock::now();
    const SolveStatus status = solver.solve(g, lbA, ubA, z, iterations);
    t.us.push_back(since_us(t0));
    t.iterations.push_back(iterations);
    if (status != SolveStatus::kOptimal) {
      ++t.not_optimal;
      z.setZero();
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::string csv_path;
  CLI::App app{"perf_scaling: condensing and solve time against N_P x N_C, both solvers",
               "perf_scaling"};
  app.set_version_flag("--version", std::string("perf_scaling ") + ANTISWAY_VERSION);
  app.add_option("--csv", csv_path, "also write one row per size to this CSV file");
  if (const auto code = antisway::app::parse_command_line(app, argc, argv)) return *code;
  std::ofstream csv;
  if (!csv_path.empty()) {
    csv.open(csv_path);
    csv << "np,nc,variables,one_sided_constraints,condense_us,active_set_median_us,"
           "active_set_p99_us,active_set_max_us,active_set_iterations_median,"
           "active_set_iterations_max,ipopt_median_us,ipopt_max_us,ipopt_iterations_median,"
           "ipopt_solves,ratio_median\n";
  }
  std::printf("## Cost against problem size\n\n");
  std::printf(
      "Closed-loop linear-model run of section V's profile per size (625 solves). Active "
      "set: 5 passes over all states; Ipopt: every 25th state once. Condense: one "
      "MpcCondenser construction (median of repeats). Times in microseconds; "
      "constraints are one-sided (bounds 2 N_C + velocity rows 2 N_P).\n\n");
  std::printf(
      "| N_P | N_C | condense | active set median | active set p99 | active set max | "
      "AS iterations med / max | Ipopt median | Ipopt max | Ipopt iterations med | "
      "Ipopt / AS (median) |\n|---|---|---|---|---|---|---|---|---|---|---|\n");
  std::vector<std::string> notes;
  const auto t_start = Clock::now();
  for (int np : {30, 60, 120, 240}) {
    for (int nc : {5, 10, 20}) {
      MpcConfig c;
      c.prediction_horizon = np;
      c.control_horizon = nc;
      std::vector<double> condense_us;
      const auto t_condense = Clock::now();
      while (condense_us.size() < 5 || (since_us(t_condense) < 2e5 && condense_us.size() < 1000)) {
        const auto t0 = Clock::now();
        const MpcCondenser condenser = condense(c);
        condense_us.push_back(since_us(t0));
        if (condenser.num_variables() != nc) return 1;  // keeps the construction observable
      }
      const auto inputs = closed_loop_inputs(c);
      const MpcCondenser condenser = condense(c);
      Timing as, ip;
      for (int pass = 0; pass < 5; ++pass) {
        ActiveSetQpSolver solver(condenser.structure(), c.max_iterations);
        replay(condenser, solver, inputs, 1, as);
      }
      {
        IpoptQpSolver solver(condenser.structure(), IpoptQpSolver::Options{});
        replay(condenser, solver, inputs, 25, ip);
      }
      const perf::Quantiles qa = perf::quantiles(as.us), qi = perf::quantiles(ip.us);
      const perf::Quantiles ia = perf::quantiles(as.iterations),
                            ii = perf::quantiles(ip.iterations);
      const double cond = perf::median_of(condense_us);
      std::printf(
          "| %d | %d | %.2f | %.3f | %.3f | %.3f | %.0f / %.0f | %.0f | %.0f | %.0f | %.0f |\n", np,
          nc, cond, qa.median, qa.p99, qa.max, ia.median, ia.max, qi.median, qi.max, ii.median,
          qi.median / qa.median);
      std::fflush(stdout);
      if (csv.is_open()) {
        csv << np << ',' << nc << ',' << nc << ',' << 2 * nc + 2 * np << ',' << cond << ','
            << qa.median << ',' << qa.p99 << ',' << qa.max << ',' << ia.median << ',' << ia.max
            << ',' << qi.median << ',' << qi.max << ',' << ii.median << ',' << qi.count << ','
            << qi.median / qa.median << '\n';
      }
      if (as.not_optimal + ip.not_optimal > 0) {
        notes.push_back("N_P " + std::to_string(np) + ", N_C " + std::to_string(nc) + ": " +
                        std::to_string(as.not_optimal) + " active-set and " +
                        std::to_string(ip.not_optimal) + " Ipopt solves not optimal");
      }
    }
  }
  for (const std::string& note : notes) std::printf("\n- %s", note.c_str());
  if (notes.empty()) std::printf("\nEvery solve returned optimal.");
  std::printf("\n\nWhole measurement: %.1f s wall.\n", since_us(t_start) * 1e-6);
  return 0;
}
