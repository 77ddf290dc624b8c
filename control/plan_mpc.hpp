// One MPC plan of a scheme that may run on a hoisted rope: today's Mpc, condensed once for its
// model's rope, or with a hoist a HoistingMpc that rebuilds the model, the condensed QP and the
// offsets for the rope of each period.
// Contract: Mpc's and HoistingMpc's (SI units, MPC thread, no allocation after construction with
// the active-set solver); no I/O, threads or clocks.
#pragma once

#include <memory>

#include "control/hoisting_mpc.hpp"
#include "control/mpc.hpp"

namespace antisway::control {

enum class PlanRope {
  kFixed,    // the model's rope; a new rope means a new PlanMpc (condensing allocates)
  kHoisted,  // the rope given to each step, sway weights scaled with it (SwayWeights)
};

class PlanMpc {
 public:
  // Throws std::invalid_argument as Mpc or HoistingMpc does.
  PlanMpc(const MpcConfig& config, PlanRope rope);

  // With PlanRope::kFixed the rope is not looked at (Mpc::step); with kHoisted it is
  // HoistingMpc::step's.
  SolveStatus step(const State& x, double reference_mps, const RopeMotion& rope, MpcPlan& plan);
  void reset();
  // The next step starts from `previous`'s last solution; both must be of the same kind and sizes
  // (std::invalid_argument otherwise).
  void adopt_warm_start(const PlanMpc& previous);

 private:
  std::unique_ptr<Mpc> fixed_;
  std::unique_ptr<HoistingMpc> hoisted_;
};

}  // namespace antisway::control
