// Solve-time distribution over the states the paper's scenario really visits (issue 5).
//
// Twenty runs of section V (seed, estimator on/off and plant cart mass varied, so that the
// states differ from run to run) record every MPC input of an MPC-PID run with the active-set
// solver. Each run's inputs are then replayed, in order, through a fresh Mpc per solver (so each
// solver warm-starts from its own previous solution exactly as in the loop), and every
// Mpc::step is timed with steady_clock; both solvers see the same states in the same order
// (one pass per solver per run). A third row times the bare active-set QP
// solve (the condenser update outside the clock) for comparison with published solve times.
//
// The active-set passes run as the daemon's MPC thread does: SCHED_FIFO (priority 70, as
// rt.mpc_priority) with memory locked, where permitted, so that other processes of this shared
// machine do not preempt them; Ipopt's long passes run at normal priority (holding a CPU at
// SCHED_FIFO for minutes would starve the machine's other users). Two baselines in the same run
// tell the solver's own worst case from the machine's: a busy-wait of the active-set median's
// length timed right after every Mpc::step (same thread, same priority: its max is what
// interrupts and the hypervisor add to any sample of that length), and a second active-set pass
// over the same states with a fresh Mpc (a state that is slow by itself is slow in both passes;
// the per-state minimum of the two passes keeps that and drops one-off interruptions).
//
// Usage: perf_solve_distribution [--runs N] [--csv per_solve.csv] [--no-rt] [--no-ipopt]
// (--help, --version). Prints one Markdown section on stdout.
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/resource.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "control/active_set_qp_solver.hpp"
#include "control/mpc.hpp"
#include "control/mpc_condenser.hpp"
#include "daemon/app/run_command_line.hpp"
#include "tools/perf/quantiles.hpp"
#include "tools/perf/visited_states.hpp"
#include "tools/scenario/scenario_config.hpp"

namespace {

using namespace antisway;
using Clock = std::chrono::steady_clock;

struct RunSetup {
  unsigned seed;
  bool estimator;
  double cart_mass_kg;
};

// Run i: seeds 1..N, estimator on every other run, plant cart mass spread over +-10 % of the
// paper's 49.4 kg (the controller keeps Table I's model).
RunSetup setup_of(int i, int runs) {
  const double spread = runs > 1 ? static_cast<double>(i) / (runs - 1) : 0.5;
  return {static_cast<unsigned>(i + 1), i % 2 == 1, 49.4 * (0.9 + 0.2 * spread)};
}

// Involuntary context switches of this thread so far: a sample during which one happened was
// preempted (by another process on this shared machine), and its time is the scheduler's, not
// the solver's. Read outside the timed interval.
// Minor faults too: a sample that faulted a page in paid for the kernel's work, not the solver's.
struct Interruptions {
  long involuntary_switches = 0;
  long minor_faults = 0;
};
Interruptions interruptions() {
  rusage u{};
  getrusage(RUSAGE_THREAD, &u);
  return {u.ru_nivcsw, u.ru_minflt};
}

// SCHED_FIFO at `priority` for the calling thread, or back to SCHED_OTHER with priority 0.
bool set_fifo(int priority) {
  sched_param p{};
  p.sched_priority = priority;
  return pthread_setschedparam(pthread_self(), priority > 0 ? SCHED_FIFO : SCHED_OTHER, &p) == 0;
}

// Spins until `us` microseconds have passed on steady_clock: a sample of known length.
void busy_wait_us(double us) {
  const auto end = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                      std::chrono::duration<double, std::micro>(us));
  while (Clock::now() < end) {
  }
}

struct Series {
  std::vector<double> us;
  std::vector<double> us_not_preempted;
  std::vector<double> iterations;
  int not_optimal = 0;
  int faulted = 0;  // samples during which the thread took a page fault
  void add(double sample_us, int iter, control::SolveStatus status, const Interruptions& before,
           const Interruptions& after) {
    const bool preempted = after.involuntary_switches != before.involuntary_switches;
    if (after.minor_faults != before.minor_faults) ++faulted;
    us.push_back(sample_us);
    if (!preempted) us_not_preempted.push_back(sample_us);
    iterations.push_back(iter);
    if (status != control::SolveStatus::kOptimal) ++not_optimal;
  }
};

double elapsed_us(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::micro>(b - a).count();
}

void print_row(const char* name, const Series& s, bool not_preempted = false) {
  const perf::Quantiles q = perf::quantiles(not_preempted ? s.us_not_preempted : s.us);
  const perf::Quantiles it = perf::quantiles(s.iterations);
  std::printf("| %s | %zu | %.3f | %.3f | %.3f | %.3f | %.3f | %.0f / %.0f | %d |\n", name, q.count,
              q.min, q.median, q.p99, q.p999, q.max, it.median, it.max, s.not_optimal);
}

void print_ratio(const Series& num, const Series& den) {
  const perf::Quantiles a = perf::quantiles(num.us), b = perf::quantiles(den.us);
  std::printf("| ratio Ipopt / active set (Mpc::step) | | %.0f | %.0f | %.0f | %.0f | %.0f | | |\n",
              a.min / b.min, a.median / b.median, a.p99 / b.p99, a.p999 / b.p999, a.max / b.max);
}

}  // namespace

int main(int argc, char** argv) {
  int runs = 20;
  bool no_rt = false;
  bool no_ipopt = false;
  std::string csv_path;
  CLI::App app{"perf_solve_distribution: MPC solve times over the states the paper's runs visit",
               "perf_solve_distribution"};
  app.set_version_flag("--version", std::string("perf_solve_distribution ") + ANTISWAY_VERSION);
  app.add_option("--runs", runs, "scenario runs to record (default 20)");
  app.add_option("--csv", csv_path, "also write one row per solve to this CSV file");
  app.add_flag("--no-rt", no_rt, "time the active-set passes at normal priority, memory unlocked");
  app.add_flag("--no-ipopt", no_ipopt, "leave Ipopt out (its passes take minutes)");
  if (const auto code = antisway::app::parse_command_line(app, argc, argv)) return *code;
  if (runs < 1) {
    std::fprintf(stderr, "--runs must be at least 1\n");
    return 2;
  }
  bool realtime = !no_rt;
  const bool with_ipopt = !no_ipopt;

  constexpr int kMpcPriority = 70;  // the daemon's rt.mpc_priority
  bool memory_locked = false;
  if (realtime) {
    memory_locked = mlockall(MCL_CURRENT) == 0;
    munlockall();
    realtime = set_fifo(kMpcPriority);
    set_fifo(0);
  }
  Series active_set, ipopt, bare, baseline, per_state_min;
  double max_force_gap_n = 0.0;
  std::ofstream csv;
  if (!csv_path.empty()) {
    csv.open(csv_path);
    csv << "run,solve,active_set_step_us,ipopt_step_us,active_set_qp_us,active_set_iterations,"
           "ipopt_iterations\n";
  }
  const auto t_start = Clock::now();
  for (int r = 0; r < runs; ++r) {
    const RunSetup setup = setup_of(r, runs);
    scenario::ScenarioFile f = scenario::paper_scenario();
    f.scenario.seed = setup.seed;
    f.scenario.sensors.seed = setup.seed;
    f.scenario.plant.crane.cart_mass_kg = setup.cart_mass_kg;
    f.controller.scheme.mpc.solver = control::QpSolverKind::kActiveSet;
    const auto inputs = perf::visited_mpc_inputs(f, control::SchemeKind::kMpcPid, setup.estimator);

    control::MpcConfig as_config = f.controller.scheme.mpc;
    control::MpcConfig ip_config = as_config;
    ip_config.solver = control::QpSolverKind::kIpopt;
    control::Mpc as_mpc(as_config), ip_mpc(ip_config);

    // The bare solve, warm-started the way Mpc::step does it (shifted previous sequence).
    const control::MpcCondenser condenser(
        control::discretize_zoh(control::continuous_model(as_config.model), as_config.period_s),
        control::OcpSettings{as_config.prediction_horizon, as_config.control_horizon,
                             as_config.weight_sway_rate, as_config.weight_force,
                             as_config.weight_sway_angle},
        as_config.limits);
    control::ActiveSetQpSolver solver(condenser.structure(), as_config.max_iterations);
    const int n = condenser.num_variables(), m = condenser.num_general_constraints();
    Eigen::VectorXd g(n), lbA(m), ubA(m), z = Eigen::VectorXd::Zero(n);

    // One pass per solver over the same inputs, in order: interleaving them would have every
    // active-set solve start with caches full of Ipopt's data.
    std::vector<double> as_force(inputs.size()), ip_force(inputs.size());
    std::vector<double> as_us, ip_us, bare_us;
    std::vector<int> as_iter, ip_iter;
    control::MpcPlan plan;
    // Memory locked (current pages only: locking Ipopt's future allocations would slow it down)
    // and SCHED_FIFO, as the daemon's MPC thread.
    if (memory_locked) mlockall(MCL_CURRENT);
    if (realtime) set_fifo(kMpcPriority);
    const double wait_us = active_set.us.empty() ? 0.45 : perf::median_of(active_set.us);
    for (std::size_t k = 0; k < inputs.size(); ++k) {
      Interruptions before = interruptions();
      auto t0 = Clock::now();
      const auto status = as_mpc.step(inputs[k].x, inputs[k].reference_mps, plan);
      auto t1 = Clock::now();
      active_set.add(elapsed_us(t0, t1), plan.iterations, status, before, interruptions());
      as_force[k] = plan.force_n;
      as_us.push_back(elapsed_us(t0, t1));
      as_iter.push_back(plan.iterations);
      before = interruptions();
      t0 = Clock::now();
      busy_wait_us(wait_us);
      t1 = Clock::now();
      baseline.add(elapsed_us(t0, t1), 0, control::SolveStatus::kOptimal, before, interruptions());
    }
    {
      control::Mpc replay(as_config);
      for (std::size_t k = 0; k < inputs.size(); ++k) {
        const Interruptions before = interruptions();
        const auto t0 = Clock::now();
        const auto status = replay.step(inputs[k].x, inputs[k].reference_mps, plan);
        const auto t1 = Clock::now();
        per_state_min.add(std::min(as_us[k], elapsed_us(t0, t1)), plan.iterations, status, before,
                          interruptions());
      }
    }
    for (std::size_t k = 0; k < inputs.size(); ++k) {
      condenser.update(inputs[k].x, inputs[k].reference_mps, g, lbA, ubA);
      int iterations = 0;
      const Interruptions before = interruptions();
      const auto t0 = Clock::now();
      const auto status = solver.solve(g, lbA, ubA, z, iterations);
      const auto t1 = Clock::now();
      bare.add(elapsed_us(t0, t1), iterations, status, before, interruptions());
      bare_us.push_back(elapsed_us(t0, t1));
    }
    if (realtime) set_fifo(0);
    if (memory_locked) munlockall();
    for (std::size_t k = 0; with_ipopt && k < inputs.size(); ++k) {
      const Interruptions before = interruptions();
      const auto t0 = Clock::now();
      const auto status = ip_mpc.step(inputs[k].x, inputs[k].reference_mps, plan);
      const auto t1 = Clock::now();
      ipopt.add(elapsed_us(t0, t1), plan.iterations, status, before, interruptions());
      ip_force[k] = plan.force_n;
      ip_us.push_back(elapsed_us(t0, t1));
      ip_iter.push_back(plan.iterations);
    }
    for (std::size_t k = 0; k < inputs.size(); ++k) {
      max_force_gap_n = std::max(max_force_gap_n, std::abs(as_force[k] - ip_force[k]));
      if (csv.is_open()) {
        csv << r << ',' << k << ',' << as_us[k] << ',' << ip_us[k] << ',' << bare_us[k] << ','
            << as_iter[k] << ',' << ip_iter[k] << '\n';
      }
    }
  }
  const double wall_s = std::chrono::duration<double>(Clock::now() - t_start).count();

  const perf::Quantiles a = perf::quantiles(active_set.us), b = perf::quantiles(bare.us);
  const perf::Quantiles an = perf::quantiles(active_set.us_not_preempted);
  const perf::Quantiles bn = perf::quantiles(bare.us_not_preempted);
  std::printf("## Solve-time distribution over the paper scenario's states\n\n");
  std::printf(
      "%d runs of section V (MPC-PID, seeds 1..%d, estimator on in every other run, "
      "plant cart mass %.1f..%.1f kg), %zu MPC solves per solver on the same states, "
      "one pass per solver (and a replay pass for the active set's per-state minimum). Times in "
      "microseconds, steady_clock per solve (its own cost, %.3f us, "
      "included). Iterations: active-set changes / Ipopt iterations. Active-set passes and the "
      "baseline %s.\n\n",
      runs, runs, setup_of(0, runs).cart_mass_kg, setup_of(runs - 1, runs).cart_mass_kg,
      active_set.us.size(), perf::clock_overhead_us(),
      realtime ? (memory_locked ? "at SCHED_FIFO 70 with memory locked (as the daemon's MPC thread)"
                                : "at SCHED_FIFO 70 (memory locking refused)")
               : "at normal priority (SCHED_FIFO not permitted or --no-rt)");
  std::printf(
      "| solver | solves | min | median | p99 | p99.9 | max | iterations median / max | "
      "not optimal |\n|---|---|---|---|---|---|---|---|---|\n");
  print_row("active set, Mpc::step", active_set);
  if (with_ipopt) print_row("Ipopt, Mpc::step", ipopt);
  print_row("active set, QP solve only", bare);
  print_row("active set, Mpc::step, not preempted", active_set, true);
  print_row("active set, QP solve only, not preempted", bare, true);
  print_row("active set, Mpc::step, per-state min of 2 passes", per_state_min);
  print_row("baseline: busy-wait of the active-set median after each step", baseline);
  if (with_ipopt) print_ratio(ipopt, active_set);
  if (with_ipopt) {
    std::printf("\nLargest |u_bar_1| difference between the solvers on the same state: %.3g N.\n",
                max_force_gap_n);
  } else {
    std::printf("\n(--no-ipopt: Ipopt not run.)\n");
  }
  std::printf(
      "Goals (issue 5, active set): p99 <= 1 us: Mpc::step %.3f us (%s), QP solve %.3f us "
      "(%s); max <= 50 us: Mpc::step %.3f us (%s), QP solve %.3f us (%s).\n",
      a.p99, a.p99 <= 1.0 ? "met" : "missed", b.p99, b.p99 <= 1.0 ? "met" : "missed", a.max,
      a.max <= 50.0 ? "met" : "missed", b.max, b.max <= 50.0 ? "met" : "missed");
  std::printf(
      "Without the %zu / %zu preempted samples (an involuntary context switch during the "
      "solve, getrusage): Mpc::step p99 %.3f us, max %.3f us; QP solve p99 %.3f us, max "
      "%.3f us.\n",
      active_set.us.size() - active_set.us_not_preempted.size(),
      bare.us.size() - bare.us_not_preempted.size(), an.p99, an.max, bn.p99, bn.max);
  const perf::Quantiles base = perf::quantiles(baseline.us);
  const perf::Quantiles psm = perf::quantiles(per_state_min.us);
  std::printf(
      "Baselines in the same run: the busy-wait of %.3f us (the active-set median) timed after "
      "each step took up to %.3f us (p99.9 %.3f us), which the machine adds to any sample of "
      "that length; Mpc::step max / busy-wait max = %.2f. The slowest state by itself (per-state "
      "minimum of two passes) took %.3f us (p99 %.3f us). Samples with a page fault: Mpc::step "
      "%d, QP solve %d, busy-wait %d.\n",
      base.min, base.max, base.p999, a.max / base.max, psm.max, psm.p99, active_set.faulted,
      bare.faulted, baseline.faulted);
  std::printf("Whole measurement: %.1f s wall.\n", wall_s);
  return 0;
}
