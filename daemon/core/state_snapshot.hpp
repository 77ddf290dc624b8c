#pragma once
// What the 1 kHz loop and the MPC stage exchange, as plain values for latest-value mailboxes:
// the state snapshot (RT -> MPC) and the plan message (MPC -> RT), and the two interfaces the
// loop writes and reads them through. The daemon backs them with rt::LatestMailbox; the lockstep
// harness with InlineMpc (inline_mpc.hpp), which solves synchronously when a snapshot arrives.

#include <array>
#include <cstdint>
#include <type_traits>

#include "control/mpc.hpp"
#include "control/qp_solver.hpp"
#include "daemon/core/supervisor.hpp"

namespace antisway::core {

struct StateSnapshot {
  std::uint64_t tick = 0;       // the loop's tick counter (PID periods since the loop started)
  std::int64_t time_ns = 0;     // the time passed to that tick
  bool estimate_valid = false;  // false until the first complete measurement
  // The state the controller uses: (cart position m, cart velocity m/s, theta rad, theta_dot
  // rad/s).
  std::array<double, 4> state{};
  double reference_mps = 0.0;        // the operator reference (6) after the supervisor
  double force_n = 0.0;              // the force commanded on the previous tick
  double force_disturbance_n = 0.0;  // the estimator's unmodelled force
  double rope_length_m = 0.0;        // from the swing (the configured rope until estimated)
  double rope_speed_mps = 0.0;       // with a hoist its measured rope speed (> 0 pays out)
  // Measurements of this tick.
  double measured_position_m = 0.0, measured_velocity_mps = 0.0, measured_theta_rad = 0.0;
  bool theta_ok = false;
  bool forward = false, backward = false;
  std::uint16_t statusword = 0;
  SupervisorState supervisor = SupervisorState::kStartUp;
};
static_assert(std::is_trivially_copyable_v<StateSnapshot>);

struct PlanMessage {
  control::MpcPlan plan;
  std::uint64_t first_tick = 0;  // the snapshot the plan was computed from: its first sub-step
  control::SolveStatus status = control::SolveStatus::kNotSolved;
  bool usable = false;        // solved (optimal or iteration cap) with a finite force
  double solve_time_s = 0.0;  // filled by the caller that owns a clock (0 in lockstep)
};
static_assert(std::is_trivially_copyable_v<PlanMessage>);

class SnapshotSink {
 public:
  virtual ~SnapshotSink() = default;
  virtual void publish(const StateSnapshot& snapshot) noexcept = 0;
};

class PlanSource {
 public:
  virtual ~PlanSource() = default;
  // True and `out` filled if a plan arrived since the last call.
  virtual bool take(PlanMessage& out) noexcept = 0;
};

// Adapters to any latest-value mailbox with write(const T&) / read(T&) (rt::LatestMailbox).
template <typename Mailbox>
class MailboxSnapshotSink final : public SnapshotSink {
 public:
  explicit MailboxSnapshotSink(Mailbox& mailbox) : mailbox_(mailbox) {}
  void publish(const StateSnapshot& snapshot) noexcept override { mailbox_.write(snapshot); }

 private:
  Mailbox& mailbox_;
};

template <typename Mailbox>
class MailboxPlanSource final : public PlanSource {
 public:
  explicit MailboxPlanSource(Mailbox& mailbox) : mailbox_(mailbox) {}
  bool take(PlanMessage& out) noexcept override { return mailbox_.read(out); }

 private:
  Mailbox& mailbox_;
};

}  // namespace antisway::core
