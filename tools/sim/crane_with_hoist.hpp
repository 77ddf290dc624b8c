#pragma once
// The hoisting crane with its hoist drive: what crane-sim's node 4 will step (issue 15). The
// drive's speed loop runs at its own period inside each step, with its force held over one loop
// period (as a drive's current loop holds it); the brake follows the drive's enable.

#include "tools/sim/hoist_drive.hpp"
#include "tools/sim/hoisting_crane.hpp"

namespace antisway::sim {

class CraneWithHoist {
 public:
  // Throws std::invalid_argument for a loop period that is not positive (and what the plant and
  // the drive throw for theirs).
  CraneWithHoist(const HoistingPlantParams& plant, const HoistDriveParams& drive,
                 double drive_loop_period_s);
  void reset(const HoistingState& s);  // the drive disabled, the brake closed
  // Enabling opens the brake with the drive holding the present load; disabling closes it.
  void set_hoist_enabled(bool on, double cart_force_n);
  // Advances by dt_s; the forces and the speed reference are held over the step. Returns the
  // hoist force of the last loop period.
  double step(double cart_force_n, double disturbance_n, double hoist_speed_reference_mps,
              double dt_s);
  const HoistingCrane& plant() const { return plant_; }
  const HoistDrive& drive() const { return drive_; }

 private:
  HoistingCrane plant_;
  HoistDrive drive_;
  double loop_period_s_;
};

}  // namespace antisway::sim
