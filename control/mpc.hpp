// The paper's MPC: the OCP (7)-(9) condensed once, solved every MPC period from the current
// state, the plan (forces and predicted cart velocities) handed to the velocity loop.
// Contract: SI units (N, m/s, s); step() on the MPC thread; no allocation after construction with
// the active-set solver (Ipopt allocates); no I/O, threads or clocks.
#pragma once

#include <Eigen/Dense>
#include <array>
#include <memory>

#include "control/crane_model.hpp"
#include "control/crane_params.hpp"
#include "control/qp_solver.hpp"

namespace antisway::control {

inline constexpr int kMaxControlHorizon = 32;
inline constexpr int kMaxPlanSubsteps = 128;

enum class QpSolverKind { kIpopt, kActiveSet };

struct MpcConfig {
  CraneParams model;
  Limits limits;
  double period_s = 0.024;           // T_S_MPC
  int prediction_horizon = 30;       // N_P
  int control_horizon = 5;           // N_C
  double weight_sway_rate = 5.0e-4;  // lambda_1
  double weight_sway_angle = 0.0;    // beyond the paper: weight on theta^2 (0 = cost (7))
  double weight_force = 3.0e-6;      // lambda_u
  // OcpSettings' terminal penalty (0 = none, the paper); l and wn come from `model`.
  int terminal_step = 0;
  double terminal_weight = 0.0;
  // OcpSettings::force_reference_ns_per_m (0 = cost (7)'s force penalty).
  double force_reference_ns_per_m = 0.0;
  QpSolverKind solver = QpSolverKind::kActiveSet;
  int max_iterations = 100;  // iteration cap of the chosen solver
  // PID period: the plan gives the predicted cart velocity per sub-step.
  double substep_period_s = 0.001;
};

// What one MPC solve produces. Trivially copyable so it can go through a lock-free mailbox.
struct MpcPlan {
  SolveStatus status = SolveStatus::kNotSolved;
  int iterations = 0;
  double force_n = 0.0;                 // u_bar_1
  double cart_velocity_next_mps = 0.0;  // model-predicted cart velocity at k+1 under u_bar_1
  int control_horizon = 0;
  std::array<double, kMaxControlHorizon> forces_n{};  // the whole optimal sequence U_bar
  int substeps = 0;                                   // period_s / substep_period_s
  // Predicted cart velocity at the end of each sub-step j = 1..substeps under u_bar_1
  // (element substeps-1 equals cart_velocity_next_mps).
  std::array<double, kMaxPlanSubsteps> substep_cart_velocity_mps{};
};

class Mpc {
 public:
  explicit Mpc(const MpcConfig& config);  // condenses the QP once; throws std::invalid_argument
  ~Mpc();
  Mpc(const Mpc&) = delete;
  Mpc& operator=(const Mpc&) = delete;

  // One MPC step from the current state towards payload velocity reference w1.
  // A non-finite state returns status kNonFiniteInput and leaves plan.force_n = 0.
  // Warm-starts from the shifted previous solution.
  SolveStatus step(const State& x, double reference_mps, MpcPlan& plan);

  void reset();  // forget the warm start
  // Warm-start the next step from `previous`'s last solution instead of this one's: the plan
  // that solved the previous period with other weights (a shrinking horizon's terminal step).
  // Same sizes required (std::invalid_argument otherwise); no allocation.
  void adopt_warm_start(const Mpc& previous);
  const MpcConfig& config() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace antisway::control
