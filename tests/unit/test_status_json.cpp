// DaemonStatus JSON: exact text for a hand-built status, escaping, parsing (a hand-written text,
// round trip, foreign whitespace and escapes, 64-bit integers, errors naming the key) and the
// terminal text.
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "daemon/ctl/status.hpp"

namespace antisway::ctl {
namespace {

DaemonStatus sample_status() {
  DaemonStatus s;
  s.supervisor_state.assign("fault");
  s.supervisor_reason.assign("drive heartbeat lost");
  s.add_fault(0x8130, "heartbeat lost: drive");
  s.add_fault(7, "inclinometer \"stale\"");
  s.loop.ticks = 123456789012ULL;
  s.loop.overruns = 3;
  s.loop.wakeup_latency = {12000, 40000, 80000, 120000};
  s.loop.tick_compute = {5000, 9000, 15000, 31000};
  s.memory.rt_thread_minor_faults_since_settle = 0;
  s.memory.process_minor_faults = 4321;
  s.memory.process_major_faults = 6;
  s.memory.rss_bytes = 13 * 1024 * 1024 + 512 * 1024;  // 13.5 MiB
  s.memory.locked_bytes = 12 * 1024 * 1024;
  s.mpc.solver.assign("active-set");
  s.mpc.last_solve_ns = 1234567;
  s.mpc.last_status.assign("optimal");
  s.mpc.solves = 500;
  s.mpc.fallbacks = 2;
  s.bus.interface.assign("can0");
  s.bus.state.assign("error-active");
  s.bus.tx_frames = 1000;
  s.bus.rx_frames = 3000;
  s.bus.tx_queue_full = 4;
  s.bus.error_frames = 5;
  s.bus.tx_retried = 3;
  s.bus.tx_dropped = 1;
  s.bus.recovery_attempts = 2;
  s.degraded.assign("inclinometer frozen");
  s.last_fault_reset.assign("the drive's heartbeat is still missing");
  s.drive = {true, 1, {}, 12000000, {}};
  s.drive.nmt_state.assign("operational");
  s.drive.cia402_state.assign("operation-enabled");
  s.inclinometer.present = true;
  s.inclinometer.node_id = 2;
  s.inclinometer.nmt_state.assign("pre-operational");
  s.inclinometer.heartbeat_age_ns = -1;
  s.scheme.assign("mpc-pid");
  s.rope = {1.5, 1.8326, 1.79};
  s.hoist.present = true;
  s.hoist.state.assign("enabled");
  s.hoist.rope_valid = true;
  s.hoist.rope_length_m = 2.5004;
  s.hoist.rope_speed_mps = -0.25;
  s.hoist.reference_mps = -0.3;
  s.hoist.limit.assign("upper soft limit");
  s.hoist_node.present = true;
  s.hoist_node.node_id = 4;
  s.hoist_node.nmt_state.assign("operational");
  s.hoist_node.heartbeat_age_ns = 50000000;
  s.jog.id = 3;
  s.jog.phase.assign("done");
  s.jog.reason.assign("done");
  s.jog.drive_mode.assign("torque");
  s.jog.speed_mps = -0.05;
  s.jog.distance_m = 0.05;
  s.jog.elapsed_s = 1.75;
  s.jog.travel_m = -0.0497;
  s.jog.mean_velocity_mps = -0.0499;
  s.jog.initial_sway_rad = 0.0001;
  s.jog.expected_sway_rad = 0.0129;
  s.jog.sway_peak_rad = 0.0125;
  s.jog.sway_correlation = 0.97;
  s.jog.theta_samples = 170;
  s.jog.invert_direction = true;
  s.uptime_s = 3723.5;
  return s;
}

// sample_status() as JSON, written by hand (seconds and metres to three decimals).
const std::string kSampleJson =
    R"({"version":1,"scheme":"mpc-pid","uptime_s":3723.5,)"
    R"("supervisor":{"state":"fault","reason":"drive heartbeat lost"},)"
    R"("degraded":"inclinometer frozen",)"
    R"("last_fault_reset":"the drive's heartbeat is still missing",)"
    R"("faults":[{"code":33072,"text":"heartbeat lost: drive"},)"
    R"({"code":7,"text":"inclinometer \"stale\""}],)"
    R"("loop":{"ticks":123456789012,"overruns":3,)"
    R"("wakeup_latency_ns":{"p50":12000,"p99":40000,"p99_9":80000,"max":120000},)"
    R"("tick_compute_ns":{"p50":5000,"p99":9000,"p99_9":15000,"max":31000}},)"
    R"("memory":{"rt_thread_minor_faults_since_settle":0,"process_minor_faults":4321,)"
    R"("process_major_faults":6,"rss_bytes":14155776,"locked_bytes":12582912},)"
    R"("mpc":{"solver":"active-set","last_solve_ns":1234567,"last_status":"optimal",)"
    R"("solves":500,"fallbacks":2},)"
    R"("rope":{"configured_m":1.5,"estimated_m":1.833,"filter_m":1.79},)"
    R"("hoist":{"present":true,"state":"enabled","rope_valid":true,"rope_length_m":2.5,)"
    R"("rope_speed_mps":-0.25,"reference_mps":-0.3,"limit":"upper soft limit","last_fault":""},)"
    R"("jog":{"id":3,"phase":"done","reason":"done","drive_mode":"torque","speed_mps":-0.05,)"
    R"("distance_m":0.05,"elapsed_s":1.75,"travel_m":-0.0497,"mean_velocity_mps":-0.0499,)"
    R"("initial_sway_rad":0.0001,"expected_sway_rad":0.0129,"sway_peak_rad":0.0125,)"
    R"("sway_correlation":0.97,"theta_samples":170,"drive_disabled":false,)"
    R"("invert_direction":true,"invert_sign":false},)"
    R"("bus":{"interface":"can0","state":"error-active","tx_frames":1000,"rx_frames":3000,)"
    R"("tx_queue_full":4,"error_frames":5,"tx_retried":3,"tx_dropped":1,)"
    R"("recovery_attempts":2},)"
    R"("nodes":{"drive":{"present":true,"node_id":1,"nmt":"operational",)"
    R"("heartbeat_age_ns":12000000,"cia402":"operation-enabled"},)"
    R"("inclinometer":{"present":true,"node_id":2,"nmt":"pre-operational",)"
    R"("heartbeat_age_ns":-1,"cia402":""},)"
    R"("io":{"present":false,"node_id":0,"nmt":"","heartbeat_age_ns":-1,"cia402":""},)"
    R"("hoist":{"present":true,"node_id":4,"nmt":"operational","heartbeat_age_ns":50000000,)"
    R"("cia402":""}}})"
    "\n";

TEST(StatusJson, ExactTextForAHandBuiltStatus) { EXPECT_EQ(to_json(sample_status()), kSampleJson); }

TEST(StatusJson, ParsesAHandWrittenText) {
  const DaemonStatus s = parse_status_json(kSampleJson);
  EXPECT_EQ(s.scheme.view(), "mpc-pid");
  EXPECT_DOUBLE_EQ(s.uptime_s, 3723.5);
  EXPECT_EQ(s.supervisor_state.view(), "fault");
  EXPECT_EQ(s.supervisor_reason.view(), "drive heartbeat lost");
  EXPECT_EQ(s.degraded.view(), "inclinometer frozen");
  ASSERT_EQ(s.fault_count, 2u);
  EXPECT_EQ(s.faults[0].code, 33072u);
  EXPECT_EQ(s.faults[1].code, 7u);
  EXPECT_EQ(s.faults[1].text.view(), "inclinometer \"stale\"");
  EXPECT_EQ(s.loop.ticks, 123456789012ULL);
  EXPECT_EQ(s.loop.wakeup_latency.p50_ns, 12000);
  EXPECT_EQ(s.loop.wakeup_latency.max_ns, 120000);
  EXPECT_EQ(s.loop.tick_compute.p99_ns, 9000);
  EXPECT_EQ(s.memory.rss_bytes, 14155776u);
  EXPECT_EQ(s.mpc.last_status.view(), "optimal");
  EXPECT_EQ(s.mpc.solves, 500u);
  EXPECT_DOUBLE_EQ(s.rope.configured_m, 1.5);
  EXPECT_DOUBLE_EQ(s.rope.estimated_m, 1.833);
  EXPECT_DOUBLE_EQ(s.rope.filter_m, 1.79);
  EXPECT_EQ(s.bus.interface.view(), "can0");
  EXPECT_EQ(s.bus.rx_frames, 3000u);
  EXPECT_EQ(s.bus.recovery_attempts, 2u);
  EXPECT_TRUE(s.drive.present);
  EXPECT_EQ(s.drive.node_id, 1);
  EXPECT_EQ(s.drive.nmt_state.view(), "operational");
  EXPECT_EQ(s.inclinometer.heartbeat_age_ns, -1);
  EXPECT_EQ(s.inclinometer.cia402_state.view(), "");
  EXPECT_FALSE(s.io.present);
  EXPECT_TRUE(s.hoist.present);
  EXPECT_EQ(s.hoist.state.view(), "enabled");
  EXPECT_TRUE(s.hoist.rope_valid);
  EXPECT_DOUBLE_EQ(s.hoist.rope_length_m, 2.5);
  EXPECT_DOUBLE_EQ(s.hoist.rope_speed_mps, -0.25);
  EXPECT_DOUBLE_EQ(s.hoist.reference_mps, -0.3);
  EXPECT_EQ(s.hoist.limit.view(), "upper soft limit");
  EXPECT_EQ(s.hoist.last_fault.view(), "");
  EXPECT_EQ(s.hoist_node.node_id, 4);
  EXPECT_EQ(s.hoist_node.heartbeat_age_ns, 50000000);
}

TEST(StatusJson, EscapesQuotesBackslashesAndControlCharacters) {
  DaemonStatus s;
  s.supervisor_reason.assign(
      "a\"b\\c\nd\te\x01"
      "f");
  const std::string json = to_json(s);
  EXPECT_NE(json.find(R"("reason":"a\"b\\c\nd\te\u0001f")"), std::string::npos) << json;
  EXPECT_EQ(parse_status_json(json).supervisor_reason.view(),
            "a\"b\\c\nd\te\x01"
            "f");
}

TEST(StatusJson, RoundTripKeepsEveryField) {
  const DaemonStatus in = sample_status();
  const DaemonStatus out = parse_status_json(to_json(in));
  EXPECT_EQ(out.supervisor_state, in.supervisor_state);
  EXPECT_EQ(out.supervisor_reason, in.supervisor_reason);
  ASSERT_EQ(out.fault_count, 2u);
  EXPECT_EQ(out.faults[0].code, 0x8130u);
  EXPECT_EQ(out.faults[1].text.view(), "inclinometer \"stale\"");
  EXPECT_EQ(out.loop.ticks, 123456789012ULL);
  EXPECT_EQ(out.loop.overruns, 3u);
  EXPECT_EQ(out.loop.wakeup_latency.p99_9_ns, 80000);
  EXPECT_EQ(out.loop.tick_compute.max_ns, 31000);
  EXPECT_EQ(out.memory.rt_thread_minor_faults_since_settle, 0);
  EXPECT_EQ(out.memory.process_minor_faults, 4321u);
  EXPECT_EQ(out.memory.process_major_faults, 6u);
  EXPECT_EQ(out.memory.rss_bytes, 14155776u);
  EXPECT_EQ(out.memory.locked_bytes, 12582912u);
  EXPECT_EQ(out.mpc.solver.view(), "active-set");
  EXPECT_EQ(out.mpc.last_solve_ns, 1234567);
  EXPECT_EQ(out.mpc.fallbacks, 2u);
  EXPECT_EQ(out.bus.tx_queue_full, 4u);
  EXPECT_EQ(out.bus.error_frames, 5u);
  EXPECT_EQ(out.bus.tx_retried, 3u);
  EXPECT_EQ(out.bus.tx_dropped, 1u);
  EXPECT_EQ(out.bus.recovery_attempts, 2u);
  EXPECT_EQ(out.degraded.view(), "inclinometer frozen");
  EXPECT_EQ(out.last_fault_reset.view(), "the drive's heartbeat is still missing");
  EXPECT_EQ(out.drive.cia402_state.view(), "operation-enabled");
  EXPECT_EQ(out.drive.heartbeat_age_ns, 12000000);
  EXPECT_EQ(out.inclinometer.node_id, 2);
  EXPECT_FALSE(out.io.present);
  EXPECT_EQ(out.scheme.view(), "mpc-pid");
  EXPECT_DOUBLE_EQ(out.rope.configured_m, 1.5);
  EXPECT_DOUBLE_EQ(out.rope.estimated_m, 1.833);  // JSON keeps millimetres
  EXPECT_DOUBLE_EQ(out.rope.filter_m, 1.79);
  EXPECT_EQ(out.jog.id, 3u);
  EXPECT_EQ(out.jog.phase.view(), "done");
  EXPECT_EQ(out.jog.drive_mode.view(), "torque");
  EXPECT_DOUBLE_EQ(out.jog.speed_mps, -0.05);
  EXPECT_DOUBLE_EQ(out.jog.travel_m, -0.0497);  // full precision: a fraction of a degree
  EXPECT_DOUBLE_EQ(out.jog.initial_sway_rad, 0.0001);
  EXPECT_DOUBLE_EQ(out.jog.sway_correlation, 0.97);
  EXPECT_EQ(out.jog.theta_samples, 170u);
  EXPECT_FALSE(out.jog.drive_disabled);
  EXPECT_TRUE(out.jog.invert_direction);
  EXPECT_FALSE(out.jog.invert_sign);
  EXPECT_DOUBLE_EQ(out.uptime_s, 3723.5);
}

TEST(StatusJson, ParsesForeignFormattingUnknownKeysAndUnicodeEscapes) {
  // Pretty-printed, keys reordered, an extra key, \u escapes (e-acute, and U+1F600 as a pair).
  std::string json = to_json(sample_status());
  json.replace(json.find(R"("reason":"drive heartbeat lost")"),
               std::string(R"("reason":"drive heartbeat lost")").size(),
               "\"reason\" : \"caf\\u00e9 \\ud83d\\ude00\",\n  \"future_key\": [1, 2.5e3, null]");
  const DaemonStatus s = parse_status_json(json);
  EXPECT_EQ(s.supervisor_reason.view(), "caf\xC3\xA9 \xF0\x9F\x98\x80");
}

TEST(StatusJson, ErrorsNameTheKey) {
  std::string json = to_json(sample_status());
  std::string missing_memory = json;
  missing_memory.replace(missing_memory.find("\"rss_bytes\""), 11, "\"rss_bites\"");
  try {
    parse_status_json(missing_memory);
    FAIL() << "missing memory key accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("memory.rss_bytes"), std::string::npos) << e.what();
  }
  std::string missing = json;
  missing.replace(missing.find("\"tx_queue_full\""), 15, "\"tx_queue_fool\"");
  try {
    parse_status_json(missing);
    FAIL() << "missing key accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("bus.tx_queue_full"), std::string::npos) << e.what();
  }
  // A daemon from before the hoist: neither "hoist" nor "nodes.hoist"; read as no hoist.
  std::string before_hoist = json;
  const std::size_t h0 = before_hoist.find(R"("hoist":{"present":true,"state")");
  before_hoist.erase(h0, before_hoist.find('}', h0) + 2 - h0);
  const std::size_t n0 = before_hoist.find(R"(,"hoist":{"present":true,"node_id":4)");
  before_hoist.erase(n0, before_hoist.find('}', n0) + 1 - n0);
  const DaemonStatus old = parse_status_json(before_hoist);
  EXPECT_FALSE(old.hoist.present);
  EXPECT_FALSE(old.hoist_node.present);
  EXPECT_EQ(old.drive.node_id, 1);
  std::string missing_hoist = json;
  missing_hoist.replace(missing_hoist.find("\"rope_length_m\""), 15, "\"rope_lenght_m\"");
  try {
    parse_status_json(missing_hoist);
    FAIL() << "missing hoist key accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("hoist.rope_length_m"), std::string::npos) << e.what();
  }
  std::string wrong_type = json;
  wrong_type.replace(wrong_type.find("\"overruns\":3"), 12, "\"overruns\":\"3\"");
  try {
    parse_status_json(wrong_type);
    FAIL() << "string accepted as integer";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("loop.overruns"), std::string::npos) << e.what();
  }
  std::string version = json;
  version.replace(version.find("\"version\":1"), 11, "\"version\":2");
  EXPECT_THROW(parse_status_json(version), std::runtime_error);
  EXPECT_THROW(parse_status_json(json.substr(0, json.size() / 2)), std::runtime_error);
  EXPECT_THROW(parse_status_json("{} trailing"), std::runtime_error);
}

// Replaces the first `from` in `text` by `to` (the test fails when `from` is missing).
std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return at == std::string::npos ? text : text.replace(at, from.size(), to);
}

// The error parse_status_json throws for `json`, or "accepted".
std::string parse_error(const std::string& json) {
  try {
    parse_status_json(json);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "accepted";
}

TEST(StatusJson, ReadsSixtyFourBitIntegersExactly) {
  const DaemonStatus s = parse_status_json(
      replaced(replaced(kSampleJson, R"("ticks":123456789012)", R"("ticks":18446744073709551615)"),
               R"("heartbeat_age_ns":-1,"cia402":"")",
               R"("heartbeat_age_ns":-9223372036854775808,"cia402":"")"));
  EXPECT_EQ(s.loop.ticks, 18446744073709551615ULL);
  EXPECT_EQ(s.inclinometer.heartbeat_age_ns, INT64_MIN);
}

TEST(StatusJson, WrongTypesAndRangesNameTheKey) {
  struct Case {
    std::string from, to, key;
  };
  const Case cases[] = {
      {R"("ticks":123456789012)", R"("ticks":-1)", "loop.ticks"},
      {R"("ticks":123456789012)", R"("ticks":1.5)", "loop.ticks"},
      {R"("p99_9":80000)", R"("p99_9":9223372036854775808)", "loop.wakeup_latency_ns.p99_9"},
      {R"("scheme":"mpc-pid")", R"("scheme":7)", "scheme"},
      {R"("uptime_s":3723.5)", R"("uptime_s":"soon")", "uptime_s"},
      {R"("present":true)", R"("present":1)", "hoist.present"},
      {R"("drive":{"present":true)", R"("drive":{"present":1)", "nodes.drive.present"},
      {R"("node_id":2)", R"("node_id":128)", "nodes.inclinometer.node_id"},
      {R"("code":7)", R"("code":4294967296)", "faults[1].code"},
      {R"("supervisor":{)", R"("supervisor":[],"x":{)", "supervisor"},
      {R"("faults":[)", R"("faults":{"n":0},"x":[)", "faults"},
      {R"("degraded":"inclinometer frozen")", R"("degraded":["inclinometer frozen"])", "degraded"},
  };
  for (const Case& c : cases) {
    const std::string error = parse_error(replaced(kSampleJson, c.from, c.to));
    EXPECT_NE(error.find(c.key + " "), std::string::npos) << c.to << ": " << error;
  }
}

TEST(StatusJson, MalformedTextIsAnError) {
  EXPECT_NE(parse_error(kSampleJson.substr(0, kSampleJson.size() / 2)).find("parse error"),
            std::string::npos);
  EXPECT_NE(parse_error("{} trailing").find("parse error"), std::string::npos);
  EXPECT_NE(parse_error("[1,2]").find("the status should be an object"), std::string::npos);
  EXPECT_NE(parse_error("{}").find("missing key version"), std::string::npos);
}

TEST(FixedText, TruncatesWithoutSplittingUtf8) {
  FixedText<6> t;            // room for 5 bytes
  t.assign("abcd\xC3\xA9");  // "abcd" + e-acute (2 bytes) = 6 bytes: the e-acute must go whole
  EXPECT_EQ(t.view(), "abcd");
  t.assign("abc\xC3\xA9");  // exactly 5 bytes: fits
  EXPECT_EQ(t.view(), "abc\xC3\xA9");
  t.assign("toolongtext");
  EXPECT_EQ(t.view(), "toolo");
}

TEST(StatusJson, FaultListKeepsTheFirstEight) {
  DaemonStatus s;
  for (int i = 0; i < 8; ++i) EXPECT_TRUE(s.add_fault(static_cast<std::uint32_t>(i), "f"));
  EXPECT_FALSE(s.add_fault(99, "ninth"));
  EXPECT_EQ(parse_status_json(to_json(s)).fault_count, 8u);
}

TEST(StatusText, ShowsStateFaultsPercentilesAndNodes) {
  const std::string text = to_text(sample_status());
  EXPECT_NE(text.find("state:    fault (drive heartbeat lost)\n"), std::string::npos) << text;
  EXPECT_NE(text.find("up 01h02m03s"), std::string::npos) << text;
  EXPECT_NE(text.find("  0x8130  heartbeat lost: drive\n"), std::string::npos) << text;
  EXPECT_NE(text.find("123456789012 ticks, 3 overruns"), std::string::npos) << text;
  EXPECT_NE(text.find("p50 12.0 us, p99 40.0 us, p99.9 80.0 us, max 120.0 us"), std::string::npos)
      << text;
  EXPECT_NE(text.find("memory:   RSS 13.5 MiB (locked 12.0 MiB), RT thread minor page faults 0 "
                      "since the loop settled, process 4321 minor / 6 major\n"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("last solve 1.23 ms (optimal)"), std::string::npos) << text;
  EXPECT_NE(
      text.find("tx queue full 4 (retried 3, dropped 1), error frames 5, recovery attempts 2"),
      std::string::npos)
      << text;
  EXPECT_NE(text.find("DEGRADED: inclinometer frozen (open-loop ZV-shaped reference, no sway "
                      "feedback)\n"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("fault reset: the drive's heartbeat is still missing\n"), std::string::npos)
      << text;
  // 1.8326 / 1.5 = +22 %.
  EXPECT_NE(text.find("rope:     1.50 m configured, 1.83 m from the swing (+22 %), filter on "
                      "1.79 m\n"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("jog:      3 done: done (travel -0.0497 m, sway correlation +0.97; "
                      "antiswayctl jog prints the verdict)\n"),
            std::string::npos)
      << text;
  EXPECT_EQ(to_text(DaemonStatus{}).find("jog:"), std::string::npos);  // none asked for
  DaemonStatus no_estimate = sample_status();
  no_estimate.rope.estimated_m = 0.0;
  EXPECT_NE(to_text(no_estimate)
                .find("rope:     1.50 m configured, not estimated yet (too little swing)\n"),
            std::string::npos);
  EXPECT_EQ(to_text(DaemonStatus{}).find("DEGRADED"), std::string::npos);
  EXPECT_NE(text.find("node 1, NMT operational, heartbeat 12.00 ms ago, CiA 402 operation-enabled"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("node 2, NMT pre-operational, no heartbeat yet"), std::string::npos) << text;
  EXPECT_NE(text.find("io            not configured"), std::string::npos) << text;
  EXPECT_NE(text.find("hoist:    enabled, rope 2.500 m, -0.250 m/s, reference -0.300 m/s, at the "
                      "upper soft limit\n"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("hoist         node 4, NMT operational, heartbeat 50.00 ms ago"),
            std::string::npos)
      << text;
  DaemonStatus lost = sample_status();
  lost.hoist.rope_valid = false;
  lost.hoist.limit.assign("none");
  lost.hoist.last_fault.assign("hoist feedback lost");
  EXPECT_NE(to_text(lost).find("rope 2.500 m (not valid), -0.250 m/s, reference -0.300 m/s, last "
                               "fault: hoist feedback lost\n"),
            std::string::npos)
      << to_text(lost);
  EXPECT_EQ(to_text(DaemonStatus{}).find("hoist"), std::string::npos) << "no hoist section";
  EXPECT_NE(to_text(DaemonStatus{}).find("faults:   none"), std::string::npos);
  EXPECT_NE(to_text(DaemonStatus{}).find("RT thread minor page faults - (loop not settled yet)"),
            std::string::npos);
}

}  // namespace
}  // namespace antisway::ctl
