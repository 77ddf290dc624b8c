// PDO encode/decode through the generic mapping (drivers/canopen/pdo.hpp) against a hand-written
// memcpy codec for the same fixed layout, the fastest a codec for one known mapping can be. The
// mappings are the drive's real ones (cia402_drive.cpp): RPDO1 in CST (controlword u16 + target
// torque i16), RPDO1 in CSV (controlword u16 + target velocity i32 + torque offset i16), and TPDO1
// (statusword u16 + velocity actual i32). The hand codec assumes a little-endian host, which is
// what the x86-64 and ARM64 targets are; the generic one does not.
#include <benchmark/benchmark.h>

#include <array>
#include <cstdint>
#include <cstring>

#include "drivers/canopen/pdo.hpp"

namespace {

using antisway::drivers::CanFrame;
using namespace antisway::drivers::canopen;

const PdoMapping& rpdo_cst() {
  static const PdoMapping m{PdoEntry::u16(0x6040, 0), PdoEntry::i16(0x6071, 0)};
  return m;
}
const PdoMapping& rpdo_csv() {
  static const PdoMapping m{PdoEntry::u16(0x6040, 0), PdoEntry::i32(0x60FF, 0),
                            PdoEntry::i16(0x60B2, 0)};
  return m;
}
const PdoMapping& tpdo_status_velocity() {
  static const PdoMapping m{PdoEntry::u16(0x6041, 0), PdoEntry::i32(0x606C, 0)};
  return m;
}

void BM_PdoEncodeCst(benchmark::State& state) {
  CanFrame frame;
  std::array<std::int64_t, 2> values{0x000F, 0};
  for (auto _ : state) {
    values[1] = (values[1] + 7) & 0x3FF;  // a changing torque, in range
    benchmark::DoNotOptimize(encode_pdo(rpdo_cst(), values, frame));
    benchmark::DoNotOptimize(frame);
  }
}
BENCHMARK(BM_PdoEncodeCst);

void BM_MemcpyEncodeCst(benchmark::State& state) {
  CanFrame frame;
  const std::uint16_t controlword = 0x000F;
  std::int16_t torque = 0;
  for (auto _ : state) {
    torque = static_cast<std::int16_t>((torque + 7) & 0x3FF);
    std::memcpy(&frame.data[0], &controlword, 2);
    std::memcpy(&frame.data[2], &torque, 2);
    frame.len = 4;
    benchmark::DoNotOptimize(frame);
  }
}
BENCHMARK(BM_MemcpyEncodeCst);

void BM_PdoEncodeCsv(benchmark::State& state) {
  CanFrame frame;
  std::array<std::int64_t, 3> values{0x000F, 0, 0};
  for (auto _ : state) {
    values[1] = (values[1] + 7) & 0xFFFF;
    values[2] = (values[2] + 3) & 0x3FF;
    benchmark::DoNotOptimize(encode_pdo(rpdo_csv(), values, frame));
    benchmark::DoNotOptimize(frame);
  }
}
BENCHMARK(BM_PdoEncodeCsv);

void BM_MemcpyEncodeCsv(benchmark::State& state) {
  CanFrame frame;
  const std::uint16_t controlword = 0x000F;
  std::int32_t velocity = 0;
  std::int16_t offset = 0;
  for (auto _ : state) {
    velocity = (velocity + 7) & 0xFFFF;
    offset = static_cast<std::int16_t>((offset + 3) & 0x3FF);
    std::memcpy(&frame.data[0], &controlword, 2);
    std::memcpy(&frame.data[2], &velocity, 4);
    std::memcpy(&frame.data[6], &offset, 2);
    frame.len = 8;
    benchmark::DoNotOptimize(frame);
  }
}
BENCHMARK(BM_MemcpyEncodeCsv);

CanFrame tpdo_frame() {
  CanFrame frame;
  frame.id = 0x181;
  frame.len = 6;
  frame.data = {0x37, 0x16, 0x10, 0x27, 0x00, 0x00, 0, 0};  // 0x1637, 10000
  return frame;
}

void BM_PdoDecodeStatusVelocity(benchmark::State& state) {
  CanFrame frame = tpdo_frame();
  std::array<std::int64_t, 2> values{};
  for (auto _ : state) {
    frame.data[2] = static_cast<std::uint8_t>(frame.data[2] + 1);
    benchmark::DoNotOptimize(frame);
    benchmark::DoNotOptimize(decode_pdo(tpdo_status_velocity(), frame, values));
    benchmark::DoNotOptimize(values);
  }
}
BENCHMARK(BM_PdoDecodeStatusVelocity);

void BM_MemcpyDecodeStatusVelocity(benchmark::State& state) {
  CanFrame frame = tpdo_frame();
  std::uint16_t statusword = 0;
  std::int32_t velocity = 0;
  for (auto _ : state) {
    frame.data[2] = static_cast<std::uint8_t>(frame.data[2] + 1);
    benchmark::DoNotOptimize(frame);
    // The same length check the generic decoder makes, so both reject a wrong DLC.
    if (frame.len == 6) {
      std::memcpy(&statusword, &frame.data[0], 2);
      std::memcpy(&velocity, &frame.data[2], 4);
    }
    benchmark::DoNotOptimize(statusword);
    benchmark::DoNotOptimize(velocity);
  }
}
BENCHMARK(BM_MemcpyDecodeStatusVelocity);

}  // namespace
