// The one trace CSV (daemon/ctl/trace_csv): the file's bytes against text written by hand in the
// documented format (header; t and w with 4 decimals, the rest "%.9g"), its reader on that text,
// and the CSV file writer's chunking (a trace longer than one chunk loses and repeats nothing).

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "daemon/ctl/trace_csv.hpp"

namespace antisway::ctl {
namespace {

std::string path_of(const std::string& name) {
  return std::string(ANTISWAY_BINARY_DIR) + "/" + name;
}

std::string file_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(TraceCsv, WritesTheDocumentedBytes) {
  const std::vector<TraceRow> rows = {
      {0.001, 0.5, 0.25, 1.5, -0.125, 0.01, -0.02, 12.5, 3.0, -0.75},
      {2.00049, 1.0, 1.0 / 3.0, 0.0, 0.0, 0.0, 0.0, 1e-12, 0.0, 500.0},
  };
  const std::string path = path_of("test_trace_csv.csv");
  write_trace_csv(path, rows);
  EXPECT_EQ(file_text(path),
            "t,w,payload_vel,cart_pos,cart_vel,theta,theta_dot,force,force_ff,disturbance\n"
            "0.0010,0.5000,0.25,1.5,-0.125,0.01,-0.02,12.5,3,-0.75\n"
            "2.0005,1.0000,0.333333333,0,0,0,0,1e-12,0,500\n");
}

TEST(TraceCsv, ReadsHandWrittenRowsAndRefusesOthers) {
  const std::string path = path_of("test_trace_csv_read.csv");
  std::ofstream(path) << "t,w,payload_vel,cart_pos,cart_vel,theta,theta_dot,force,force_ff,"
                         "disturbance\n"
                         "0.0010,0.5000,0.25,1.5,-0.125,0.01,-0.02,12.5,3,-0.75\n";
  const std::vector<TraceRow> rows = read_trace_csv(path);
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].t_s, 0.001);
  EXPECT_EQ(rows[0].cart_vel_mps, -0.125);
  EXPECT_EQ(rows[0].theta_dot_radps, -0.02);
  EXPECT_EQ(rows[0].disturbance_N, -0.75);

  std::ofstream(path) << "time_s,cart_pos_m\n0,0\n";
  EXPECT_THROW(read_trace_csv(path), std::runtime_error);
  std::ofstream(path) << "t,w,payload_vel,cart_pos,cart_vel,theta,theta_dot,force,force_ff,"
                         "disturbance\n1,2,3\n";
  EXPECT_THROW(read_trace_csv(path), std::runtime_error);
  EXPECT_THROW(read_trace_csv(path_of("no-such-trace.csv")), std::runtime_error);
  EXPECT_THROW(write_trace_csv("/nonexistent-dir/trace.csv", {}), std::runtime_error);
}

TEST(TraceCsv, FileWriterKeepsEveryRowAcrossChunks) {
  // 20000 rows of 10 bytes ("0000000,x" and the newline): 200 kB, several 64 kB chunks.
  const std::size_t n = 20000;
  const std::string path = path_of("test_trace_csv_chunks.csv");
  ASSERT_TRUE(write_csv_file(path, "k,x", n, [](std::string& out, std::size_t k) {
    char line[32];
    std::snprintf(line, sizeof line, "%07zu,x\n", k);
    out += line;
  }));
  const std::string text = file_text(path);
  ASSERT_EQ(text.size(), 4 + n * 10);
  EXPECT_EQ(text.substr(0, 14), "k,x\n0000000,x\n");
  EXPECT_EQ(text.substr(text.size() - 10), "0019999,x\n");
  EXPECT_EQ(text.substr(4 + 12345 * 10, 10), "0012345,x\n");
  EXPECT_FALSE(write_csv_file("/nonexistent-dir/x.csv", "k", 0, {}));
}

}  // namespace
}  // namespace antisway::ctl
