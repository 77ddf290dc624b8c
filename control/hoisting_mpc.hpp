// The MPC with a changing rope: today's OCP (7)-(9) with the model, the condensed QP and the
// constraint offsets rebuilt for the current rope length and rate whenever they change.
// Contract: SI units (N, m/s, s); step() on the MPC thread; with the active-set solver nothing is
// allocated after construction (the rebuild works in buffers sized then); no I/O, threads or
// clocks. Mpc (mpc.hpp) stays today's fixed-rope controller.
#pragma once

#include <Eigen/Dense>
#include <memory>

#include "control/hoisting_model.hpp"
#include "control/mpc.hpp"
#include "control/qp_solver.hpp"

namespace antisway::control {

// Per period the rope (l, l', l'') is frozen over the horizon: one A(l, l', l''), one
// discretisation, one condensing. The QP is rebuilt only when the rope differs from the one it was
// built for; at construction it is built by today's MpcCondenser for config.model.rope_length_m,
// so with that rope held (l' = l'' = 0) every plan is bit-for-bit Mpc::step's.
// How the cost's sway weights follow the rope. kAsConfigured: MpcConfig's weights at every length
// (the rebuilt QP is MpcCondenser's at that rope). kScaledWithRope: MpcConfig's weights are the
// configured rope's l0 and scale as the payload motion they weigh, as the tuning rule and the
// stopping plan set them: lambda_1 on theta'^2 is lambda l^2 on the payload's (l theta')^2, so
// lambda_1 (l / l0)^2; lambda_theta on theta^2 is lambda (l wn)^2 = lambda g l, so
// lambda_theta (l / l0).
enum class SwayWeights { kAsConfigured, kScaledWithRope };

class HoistingMpc {
 public:
  // Throws std::invalid_argument as Mpc does; only the active-set solver (Ipopt would allocate).
  explicit HoistingMpc(const MpcConfig& config, SwayWeights weights = SwayWeights::kAsConfigured);
  ~HoistingMpc();
  HoistingMpc(const HoistingMpc&) = delete;
  HoistingMpc& operator=(const HoistingMpc&) = delete;

  // One MPC step from state x towards payload velocity reference_mps with the rope as measured.
  // A non-finite state, reference or rope, or a length outside (0, max_rope_length_m], returns
  // kNonFiniteInput with plan.force_n = 0 and leaves the QP as it was.
  SolveStatus step(const State& x, double reference_mps, const RopeMotion& rope, MpcPlan& plan);

  void reset();  // forget the warm start
  // As Mpc::adopt_warm_start: the next step starts from `previous`'s last solution (same sizes,
  // std::invalid_argument otherwise; no allocation).
  void adopt_warm_start(const HoistingMpc& previous);
  const MpcConfig& config() const;
  // The rope the current QP was built for, and the QP (H, G, bounds) itself.
  const RopeMotion& built_for() const;
  const QpStructure& structure() const;
  // The per-step data of the current QP (what step() hands the solver); the vectors must have
  // the QP's sizes. For tests: compare with MpcCondenser::update() at the same rope.
  void update(const State& x, double reference_mps, Eigen::VectorXd& g, Eigen::VectorXd& lbA,
              Eigen::VectorXd& ubA) const;
  // The discrete model of the current QP (period_s).
  const DiscreteModel& model() const;

  static constexpr double kMaxRopeLengthM = 100.0;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace antisway::control
