// The crane-family suite (config/suite, every scheme, estimator, tuning: auto): structural truths
// and loose sanity bounds that the existing schemes meet with margin. The numbers themselves are
// the suite table's (README); these are the floors a change must not fall through unnoticed.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "tools/scenario/suite.hpp"

namespace antisway::scenario {
namespace {

const std::string kSuiteDir = std::string(ANTISWAY_SOURCE_DIR) + "/config/suite";

struct CaseRuns {
  SuiteCase c;
  std::map<std::string, SuiteRun> by_scheme;
};

// Runs the suite once for all tests (about 2 s in a release build).
const std::vector<CaseRuns>& suite() {
  static const std::vector<CaseRuns> runs = [] {
    std::vector<CaseRuns> out;
    for (const std::string& path : suite_case_paths(kSuiteDir)) {
      CaseRuns cr;
      cr.c = load_suite_case(path);
      for (const SuiteScheme& s : suite_schemes())
        cr.by_scheme.emplace(s.name, run_suite_case(cr.c, s));
      out.push_back(std::move(cr));
    }
    return out;
  }();
  return runs;
}

const CaseRuns& find_case(const std::string& name) {
  for (const auto& cr : suite()) {
    if (cr.c.name == name) return cr;
  }
  throw std::runtime_error("no suite case " + name);
}

bool is_mpc(const std::string& scheme) {
  return scheme == "mpc" || scheme == "mpc-pid" || scheme == "antisway";
}

TEST(CraneSuite, CasesAreReadStrictlyAndDescribed) {
  ASSERT_GE(suite().size(), 15u);
  ASSERT_LE(suite().size(), 30u);
  for (const auto& cr : suite()) {
    EXPECT_FALSE(cr.c.file.description.empty()) << cr.c.name;
    EXPECT_EQ(cr.c.file.controller.tuning, config::Tuning::kAuto) << cr.c.name;
    EXPECT_EQ(cr.by_scheme.size(), suite_schemes().size()) << cr.c.name;
  }
  // A file with hand-set gains (tuning: manual) is not a suite case.
  EXPECT_THROW(load_suite_case(std::string(ANTISWAY_SOURCE_DIR) + "/config/paper.yaml"),
               std::runtime_error);
}

// With a hoist: from 1 s after the later of the release and the hoist's stop, one period of the
// rope where the hoist left it.
TEST(CraneSuite, TheResidualWindowIsOnePeriodUnlessAPushCutsIt) {
  for (const auto& cr : suite()) {
    for (const auto& [scheme, run] : cr.by_scheme) {
      SuiteTimeline t = cr.c.timeline;
      const double still = rope_still_s(run.run);
      if (!run.run.hoist.empty()) t.rope_length_m = run.run.hoist.back().rope_length_m;
      const double from =
          std::isnan(still) ? t.last_release_s() : std::max(t.last_release_s(), still);
      const SuiteMetrics& m = run.metrics;
      EXPECT_NEAR(m.residual_from_s, from + 1.0, 1e-9) << cr.c.name;
      if (cr.c.name == "paper-lab-crane") {
        EXPECT_DOUBLE_EQ(m.residual_to_s, 9.0);  // the paper's 7-9 s, cut by the push at 9 s
      } else {
        EXPECT_NEAR(m.residual_to_s - m.residual_from_s, t.pendulum_period_s(), 1e-9) << cr.c.name;
      }
    }
  }
}

TEST(CraneSuite, EverySchemeFinishesEveryCaseWithinTheLimits) {
  for (const auto& cr : suite()) {
    const control::Limits& lim = cr.c.file.controller.scheme.mpc.limits;
    for (const auto& [scheme, run] : cr.by_scheme) {
      const std::string who = cr.c.name + " / " + scheme;
      const SuiteMetrics& m = run.metrics;
      ASSERT_EQ(run.run.trace.size(),
                static_cast<std::size_t>(std::lround(cr.c.file.scenario.duration_s / 0.001)))
          << who;
      EXPECT_TRUE(std::isfinite(m.residual_swing_mm)) << who;
      EXPECT_LT(m.residual_swing_mm, 2500.0) << who;  // pid on the 12 m rope: 1.6 m
      EXPECT_LT(m.peak_sway_deg, 20.0) << who;        // pid on the paper's crane: 14-15 deg
      EXPECT_TRUE(std::isfinite(m.chatter_per_s)) << who;
      EXPECT_LT(m.chatter_per_s, 100.0) << who;  // at most about 40 / s
      EXPECT_LE(run.run.metrics.peak_force_n, std::max(lim.force_max_n, -lim.force_min_n) + 1e-9)
          << who;
      EXPECT_EQ(m.solve_us_median.has_value(), is_mpc(scheme)) << who;
      // mpc and mpc-pid keep the configured rope while a hoist moves it (4 m planned, 1 m real
      // in the lifts): there some solves end at the iteration cap, a baseline's model error.
      const bool told_the_rope = !cr.c.file.scenario.hoist || scheme == "antisway";
      if (is_mpc(scheme) && told_the_rope) {
        EXPECT_EQ(m.solves_not_optimal, 0) << who;
      }
    }
  }
}

TEST(CraneSuite, PaperCaseWithThePapersGainsReproducesTheReadme) {
  // config/paper.yaml (the paper's hand-set gains) through the estimator, measured by the suite's
  // metric: its window is the README's 7-9 s, where mpc-pid leaves 2.94 deg (true state; the
  // estimator changes it by less than 3 %).
  const SuiteCase paper = [] {
    SuiteCase c;
    c.name = "paper";
    c.file = load_scenario_file(std::string(ANTISWAY_SOURCE_DIR) + "/config/paper.yaml");
    c.timeline = suite_timeline(c.file);
    return c;
  }();
  const SuiteRun r = run_suite_case(paper, SuiteScheme{"mpc-pid", control::SchemeKind::kMpcPid});
  EXPECT_DOUBLE_EQ(r.metrics.residual_from_s, 7.0);
  EXPECT_DOUBLE_EQ(r.metrics.residual_to_s, 9.0);
  EXPECT_NEAR(r.metrics.residual_swing_deg, 2.94, 0.05 * 2.94);
  EXPECT_NEAR(r.metrics.residual_swing_deg, r.run.metrics.residual_sway_deg, 1e-9);
}

TEST(CraneSuite, PlainPidSwingsMoreThanTheZvShaperOnALongPress) {
  for (const char* name :
       {"paper-lab-crane", "workshop-1t-long-press", "industrial-10t-long-press"}) {
    const CaseRuns& cr = find_case(name);
    const double pid = cr.by_scheme.at("pid").metrics.peak_sway_deg;
    const double zv = cr.by_scheme.at("zv-pid").metrics.peak_sway_deg;
    EXPECT_GT(pid, 1.5 * zv) << name;  // about 2x
  }
  // After the stop, the unshaped stop leaves a swing the shaper does not (about 140 vs 3 mm).
  const CaseRuns& w = find_case("workshop-1t-long-press");
  EXPECT_GT(w.by_scheme.at("pid").metrics.swing_after_stop_mm,
            10.0 * w.by_scheme.at("zv-pid").metrics.swing_after_stop_mm);
}

TEST(CraneSuite, AntiSwaySchemesLeaveLittleSwingOnceStopped) {
  // Where the rope is as the controller was told, the ZV shaper's stop leaves at most about 27 mm
  // (the paper's crane, stiction) and MPC-PID's at most about 22 mm, where the cart comes to rest.
  for (const auto& cr : suite()) {
    const bool rope_as_told = cr.c.file.scenario.plant.crane.rope_length_m ==
                              cr.c.file.controller.scheme.mpc.model.rope_length_m;
    const SuiteMetrics& zv = cr.by_scheme.at("zv-pid").metrics;
    const SuiteMetrics& mp = cr.by_scheme.at("mpc-pid").metrics;
    if (rope_as_told && !std::isnan(zv.swing_after_stop_mm)) {
      EXPECT_LT(zv.swing_after_stop_mm, 45.0) << cr.c.name;
    }
    if (!std::isnan(mp.swing_after_stop_mm)) {
      EXPECT_LT(mp.swing_after_stop_mm, 45.0) << cr.c.name;
    }
  }
}

TEST(CraneSuite, TheVelocityLoopsTrackAndPlainPidDoesNot) {
  // RMS payload-speed error while held (first second skipped): MPC-PID at most about 14 % of alpha,
  // plain PID at least about 59 % (the load swings around the cart's speed).
  for (const auto& cr : suite()) {
    const double mp = cr.by_scheme.at("mpc-pid").metrics.rms_speed_error_pct;
    const double pid = cr.by_scheme.at("pid").metrics.rms_speed_error_pct;
    if (std::isnan(mp)) continue;  // taps only
    EXPECT_LT(mp, 25.0) << cr.c.name;
    EXPECT_GT(pid, 40.0) << cr.c.name;
  }
}

TEST(CraneSuite, AntiswayStopsSwingFreeWithinAPeriod) {
  // antisway's release-triggered stop (the shortest swing-free stop with 0.8 of the force, at
  // least T / 3) leaves the cart at rest and the swing under 10 mm within at most about 1.16
  // pendulum periods of the release (median about 0.53; the worst, a rope 25 % longer than
  // configured, creeps to damp a 4 mm swing), and at most about 7 mm of swing after the stop; the
  // ZV shaper's stop takes at least half a period plus its ramp (about 0.51) and up to 2.2 periods
  // on the 10 t crane, where its drive sticks. It tracks like MPC-PID (at most about 14 % of alpha)
  // with less force chatter than the ZV shaper but on the paper's crane and the 1 m rope (at
  // most 1.33x).
  int faster = 0;
  for (const auto& cr : suite()) {
    const SuiteMetrics& as = cr.by_scheme.at("antisway").metrics;
    const SuiteMetrics& zv = cr.by_scheme.at("zv-pid").metrics;
    // With a hoist, the period of the rope where the hoist left it.
    SuiteTimeline final_rope = cr.c.timeline;
    const SuiteRun& as_run = cr.by_scheme.at("antisway");
    if (!as_run.run.hoist.empty()) final_rope.rope_length_m = as_run.run.hoist.back().rope_length_m;
    const double period_s = final_rope.pendulum_period_s();
    ASSERT_FALSE(std::isnan(as.settling_s)) << cr.c.name;
    EXPECT_LT(as.settling_s, 1.5 * period_s) << cr.c.name;  // the goal
    EXPECT_LT(as.swing_after_stop_mm, 10.0) << cr.c.name;
    faster += std::isnan(zv.settling_s) || as.settling_s < zv.settling_s;
    // The window from 1 s after the release holds the end of a stop longer than that second:
    // on the 10 t crane's 8-12 m ropes about 265-340 mm (zv-pid, stopping gently: 220-280).
    EXPECT_LT(as.residual_swing_mm, 450.0) << cr.c.name;
    EXPECT_LT(as.chatter_per_s, 2.0 * zv.chatter_per_s) << cr.c.name;
    if (!std::isnan(as.rms_speed_error_pct)) {
      EXPECT_LT(as.rms_speed_error_pct, 20.0) << cr.c.name;
    }
  }
  EXPECT_GE(faster, 18);  // 20 of 24
  // Where the shortest swing-free stop is over before the window (the paper's crane stops in
  // 0.55 T = 1.4 s, most of it under a second), the window sees about 7 mm; the ZV shaper's
  // stop leaves about 60 mm there.
  for (const char* name : {"paper-lab-crane", "paper-no-coulomb"}) {
    const CaseRuns& cr = find_case(name);
    EXPECT_LT(cr.by_scheme.at("antisway").metrics.residual_swing_mm, 15.0) << name;
    EXPECT_GT(cr.by_scheme.at("zv-pid").metrics.residual_swing_mm, 30.0) << name;
  }
}

TEST(CraneSuite, AntiswayComesToRestOnEveryCase) {
  // A cart must not creep after the release: antisway settles on every case, among them the
  // inclinometer mounted 0.5 deg off (before the bias estimate it crept at about 8.5 cm/s for
  // good).
  for (const auto& cr : suite()) {
    const SuiteMetrics& as = cr.by_scheme.at("antisway").metrics;
    EXPECT_FALSE(std::isnan(as.settling_s)) << cr.c.name;
    EXPECT_FALSE(std::isnan(as.stopped_s)) << cr.c.name;
  }
}

// Issue 15's goal: travel with a simultaneous lift (4 m -> 1 m of rope) or a lowering during the
// stop (1 m -> 4 m) leaves antisway at most 1.5x the residual swing of the same press on a fixed
// rope at the length where the hoist ends (measured: 1.5 mm against 4.4 mm; 1.3 mm against 79 mm
// in the residual window, 4.0 mm after the stop). The shaper that follows the measured rope
// (zv-pid) leaves far less than the one tuned once for the configured rope (zv-pid-fixed:
// 12.7 against 138 mm on the lift, 10.6 against 148 mm after the 10 t crane's lowering).
TEST(CraneSuite, TheStopStaysSwingFreeWhileTheHoistMoves) {
  const auto as = [](const std::string& name) -> const SuiteMetrics& {
    return find_case(name).by_scheme.at("antisway").metrics;
  };
  EXPECT_LE(as("hoist-1t-lift-during-travel").residual_swing_mm,
            1.5 * as("workshop-1t-short-rope").residual_swing_mm);
  EXPECT_LE(as("hoist-1t-lower-during-stop").residual_swing_mm,
            1.5 * as("workshop-1t-long-rope").residual_swing_mm);
  EXPECT_LE(as("hoist-1t-lower-during-stop").swing_after_stop_mm,
            1.5 * as("workshop-1t-long-rope").swing_after_stop_mm);
  for (const char* name : {"hoist-1t-lift-during-travel", "hoist-1t-short-rope-lift"}) {
    const CaseRuns& cr = find_case(name);
    EXPECT_LT(cr.by_scheme.at("zv-pid").metrics.residual_swing_mm,
              0.5 * cr.by_scheme.at("zv-pid-fixed").metrics.residual_swing_mm)
        << name;
  }
  // The 10 t crane's ZV stop takes longer than the residual window's 1 s (both about 260-330 mm
  // there, the braking): once the cart rests, 10.6 against 148 mm.
  const CaseRuns& ten = find_case("hoist-10t-long-rope-lower");
  EXPECT_LT(ten.by_scheme.at("zv-pid").metrics.swing_after_stop_mm,
            0.5 * ten.by_scheme.at("zv-pid-fixed").metrics.swing_after_stop_mm);
  // Without a hoist the two zv-pid rows are the same run.
  const CaseRuns& paper = find_case("paper-lab-crane");
  EXPECT_EQ(paper.by_scheme.at("zv-pid").metrics.residual_swing_mm,
            paper.by_scheme.at("zv-pid-fixed").metrics.residual_swing_mm);
}

}  // namespace
}  // namespace antisway::scenario
