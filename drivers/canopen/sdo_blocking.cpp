#include "drivers/canopen/sdo_blocking.hpp"

#include <thread>

namespace antisway::drivers::canopen {

namespace {

std::uint64_t steady_now_ns() {
  return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                        std::chrono::steady_clock::now().time_since_epoch())
                                        .count());
}

SdoResult pump_until_done(SdoClient& client, const BlockingSdoOptions& options) {
  const std::uint64_t give_up_ns =
      steady_now_ns() + static_cast<std::uint64_t>(options.total_timeout.count());
  CanBus& bus = client.bus();
  while (client.busy()) {
    const std::uint64_t now = steady_now_ns();
    bool got_any = false;
    CanFrame frame;
    while (client.busy() && bus.receive(frame)) {
      got_any = true;
      if (!client.on_frame(frame, steady_now_ns()) && options.other_frames) {
        options.other_frames(frame);
      }
    }
    client.poll(steady_now_ns());
    if (client.busy() && now >= give_up_ns) {
      client.cancel(sdo_abort::kTimedOut);
      break;
    }
    if (client.busy() && !got_any) {
      if (options.idle) {
        options.idle();
      } else {
        std::this_thread::sleep_for(std::chrono::microseconds(100));
      }
    }
  }
  return client.result();
}

SdoResult not_started(const SdoClient& client, std::uint16_t index, std::uint8_t subindex,
                      const char* reason) {
  SdoResult r;
  r.outcome = SdoOutcome::kCancelled;
  r.node = client.server();
  r.index = index;
  r.subindex = subindex;
  r.reason = reason;
  return r;
}

}  // namespace

SdoResult sdo_download(SdoClient& client, std::uint16_t index, std::uint8_t subindex,
                       std::span<const std::uint8_t> data, const BlockingSdoOptions& options) {
  switch (client.start_download(index, subindex, data, steady_now_ns())) {
    case SdoClient::StartStatus::kBusy:
      return not_started(client, index, subindex, "SDO client busy with another transfer");
    case SdoClient::StartStatus::kInvalidSize:
      return not_started(client, index, subindex, "download size is 0 or exceeds the buffer");
    case SdoClient::StartStatus::kStarted:
      break;
  }
  return pump_until_done(client, options);
}

SdoResult sdo_upload(SdoClient& client, std::uint16_t index, std::uint8_t subindex,
                     std::vector<std::uint8_t>& out, const BlockingSdoOptions& options) {
  if (client.start_upload(index, subindex, steady_now_ns()) != SdoClient::StartStatus::kStarted) {
    return not_started(client, index, subindex, "SDO client busy with another transfer");
  }
  SdoResult r = pump_until_done(client, options);
  if (r.ok()) {
    out.assign(client.data().begin(), client.data().end());
  }
  return r;
}

}  // namespace antisway::drivers::canopen
