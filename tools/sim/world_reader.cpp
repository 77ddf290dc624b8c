#include "tools/sim/world_reader.hpp"

namespace antisway::sim {

using config::Range;
using config::Section;

namespace {

void require(Section& s, const char* key, const char* what) {
  if (!s.has(key)) s.error(key, what);
}

}  // namespace

void read_plant(Section s, PlantParams& p, std::optional<HoistPlantSettings>* hoist) {
  s.number("cart_mass_kg", p.crane.cart_mass_kg, Range::positive());
  s.number("payload_mass_kg", p.crane.payload_mass_kg, Range::positive());
  s.number("rope_length_m", p.crane.rope_length_m, Range::positive());
  s.number("cart_viscous_friction_ns_per_m", p.crane.cart_viscous_friction_ns_per_m,
           Range::non_negative());
  s.number("rope_damping_nms_per_rad", p.crane.rope_damping_nms_per_rad, Range::non_negative());
  s.number("gravity_mps2", p.crane.gravity_mps2, Range::positive());
  s.number("coulomb_static_n", p.coulomb_static_n, Range::non_negative());
  s.number("coulomb_sliding_n", p.coulomb_sliding_n, Range::non_negative());
  s.number("stick_velocity_mps", p.stick_velocity_mps, Range::positive());
  s.number("max_substep_s", p.max_substep_s, Range::closed(kMinSubstepS, kMaxSubstepS));
  if (p.coulomb_sliding_n > p.coulomb_static_n) {
    s.error("coulomb_sliding_n", "sliding friction exceeds the static (break-away) friction");
  }
  if (hoist != nullptr && s.has("hoist")) {
    hoist->emplace();
    (*hoist)->initial_rope_length_m = p.crane.rope_length_m;
    Section h = s.child("hoist");
    read_hoist_plant(h, **hoist);
    h.finish();
  }
  s.finish();
}

void read_channel_noise_and_delay(Section& s, SensorChannelParams& c) {
  s.number("noise_std", c.noise_std, Range::non_negative());
  s.integer("delay_samples", c.delay_samples, Range::closed(0, kMaxDelaySamples));
}

void read_timeline(Section& s, Timeline& t) {
  s.number("duration_s", t.duration_s, Range::positive());
  if (s.has("buttons")) {
    t.buttons.clear();
    t.hoist_buttons.clear();
  }
  for (Section b : s.list("buttons")) {
    // {axis: travel (the default), direction: forward | backward} or {axis: hoist, direction:
    // up | down}, each held from press_s to release_s.
    int axis = 0;
    b.choice("axis", {"travel", "hoist"}, axis);
    int dir = 0;
    const bool hoist = axis == 1;
    const bool have_dir = hoist ? b.choice("direction", {"up", "down"}, dir)
                                : b.choice("direction", {"forward", "backward"}, dir);
    require(b, "direction", hoist ? "required (up or down)" : "required (forward or backward)");
    double press_s = 0.0, release_s = 0.0;
    b.number("press_s", press_s, Range::non_negative());
    require(b, "press_s", "required");
    b.number("release_s", release_s, Range::non_negative());
    require(b, "release_s", "required");
    if (release_s <= press_s) b.error("release_s", "must be after press_s");
    b.finish();
    if (hoist) {
      t.hoist_buttons.push_back({!have_dir || dir == 0, press_s, release_s});
    } else {
      t.buttons.push_back({!have_dir || dir == 0, press_s, release_s});
    }
  }
  if (s.has("disturbances")) t.disturbances.clear();
  for (Section d : s.list("disturbances")) {
    DisturbanceStep step;
    d.number("start_s", step.start_s, Range::non_negative());
    require(d, "start_s", "required");
    d.number("end_s", step.end_s, Range::non_negative());
    d.number("force_n", step.force_n, Range::any());
    require(d, "force_n", "required");
    if (step.end_s <= step.start_s) d.error("end_s", "must be after start_s");
    d.finish();
    t.disturbances.push_back(step);
  }
}

}  // namespace antisway::sim
