#include "drivers/devices/operator_inputs.hpp"

#include <gpiod.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace antisway::drivers {

Debouncer::Debouncer(unsigned samples) : samples_(samples) {
  if (samples == 0) throw std::invalid_argument("debounce: samples must be at least 1");
}

bool Debouncer::update(bool level) {
  if (level == state_) {
    run_ = 0;
  } else if (++run_ >= samples_) {
    state_ = level;
    run_ = 0;
  }
  return state_;
}

void Debouncer::reset(bool state) {
  state_ = state;
  run_ = 0;
}

ButtonDecoder::ButtonDecoder(unsigned debounce_samples, bool active_low)
    : forward_(debounce_samples), backward_(debounce_samples), active_low_(active_low) {}

ButtonState ButtonDecoder::update(bool forward_level, bool backward_level) {
  forward_.update(forward_level != active_low_);
  backward_.update(backward_level != active_low_);
  return state();
}

void ButtonDecoder::reset() {
  forward_.reset();
  backward_.reset();
}

const char* to_string(InputHealth health) {
  switch (health) {
    case InputHealth::kOk:
      return "ok";
    case InputHealth::kNoData:
      return "no input sample yet";
    case InputHealth::kStale:
      return "inputs stale";
    case InputHealth::kReadError:
      return "input read error";
    case InputHealth::kLinesLost:
      return "GPIO lines lost (chip gone)";
  }
  return "unknown input health";
}

namespace {
const Cia401InputsConfig& checked(const Cia401InputsConfig& c) {
  if (!canopen::is_valid_node_id(c.node)) {
    throw std::invalid_argument("CiA 401 inputs: node id " + std::to_string(c.node) +
                                " is outside 1..127");
  }
  if (c.forward_bit > 63 || c.backward_bit > 63) {
    throw std::invalid_argument("CiA 401 inputs: button bit numbers must be 0..63, got forward " +
                                std::to_string(c.forward_bit) + ", backward " +
                                std::to_string(c.backward_bit));
  }
  if (c.forward_bit == c.backward_bit) {
    throw std::invalid_argument("CiA 401 inputs: forward and backward use the same bit " +
                                std::to_string(c.forward_bit));
  }
  if (!c.hoist_buttons) return c;
  if (c.hoist_up_bit > 63 || c.hoist_down_bit > 63) {
    throw std::invalid_argument("CiA 401 inputs: hoist button bit numbers must be 0..63, got up " +
                                std::to_string(c.hoist_up_bit) + ", down " +
                                std::to_string(c.hoist_down_bit));
  }
  for (unsigned bit : {c.hoist_up_bit, c.hoist_down_bit}) {
    if (bit == c.forward_bit || bit == c.backward_bit) {
      throw std::invalid_argument("CiA 401 inputs: hoist button bit " + std::to_string(bit) +
                                  " is already a travel button's");
    }
  }
  if (c.hoist_up_bit == c.hoist_down_bit) {
    throw std::invalid_argument("CiA 401 inputs: hoist up and down use the same bit " +
                                std::to_string(c.hoist_up_bit));
  }
  return c;
}

// The payload bytes the configured bits need.
unsigned needed_bytes(const Cia401InputsConfig& c) {
  unsigned top = std::max(c.forward_bit, c.backward_bit);
  if (c.hoist_buttons) top = std::max({top, c.hoist_up_bit, c.hoist_down_bit});
  return top / 8 + 1;
}

bool bit_of(const CanFrame& f, unsigned bit) { return (f.data[bit / 8] >> (bit % 8)) & 1u; }
}  // namespace

Cia401Inputs::Cia401Inputs(const Cia401InputsConfig& config)
    : config_(checked(config)),
      cob_id_(config.tpdo1_cob_id ? config.tpdo1_cob_id : canopen::tpdo_cob_id(1, config.node)),
      decoder_(config.debounce_samples, config.active_low),
      hoist_decoder_(config.debounce_samples, config.active_low),
      age_(config.stale_after_ns, config.sync_period_ns) {}

InputFrameStatus Cia401Inputs::on_frame(const CanFrame& frame, std::uint64_t now_ns) {
  if (frame.extended || frame.id != cob_id_) return InputFrameStatus::kNotForThisDevice;
  if (frame.rtr || frame.len < needed_bytes(config_) || frame.len > 8) {
    ++malformed_frames_;
    return InputFrameStatus::kMalformed;
  }
  if (health_ != InputHealth::kOk) {  // a press after a gap is debounced anew
    decoder_.reset();
    hoist_decoder_.reset();
  }
  decoder_.update(bit_of(frame, config_.forward_bit), bit_of(frame, config_.backward_bit));
  if (config_.hoist_buttons) {
    hoist_decoder_.update(bit_of(frame, config_.hoist_up_bit),
                          bit_of(frame, config_.hoist_down_bit));
  }
  age_.arrived(frame.timestamp_ns ? frame.timestamp_ns : now_ns);
  health_ = InputHealth::kOk;
  return InputFrameStatus::kSample;
}

ButtonState Cia401Inputs::update(std::uint64_t now_ns) {
  if (!age_.has_value()) {
    health_ = InputHealth::kNoData;
    return {};
  }
  if (age_.stale(now_ns)) {
    health_ = InputHealth::kStale;
    return {};
  }
  health_ = InputHealth::kOk;
  ButtonState b = decoder_.state();
  const ButtonState hoist = hoist_decoder_.state();  // released without hoist buttons
  b.hoist_up = hoist.forward;
  b.hoist_down = hoist.backward;
  return b;
}

GpioInputs::GpioInputs(const GpioInputsConfig& config)
    : config_(config),
      decoder_(config.debounce_samples, config.active_low),
      hoist_decoder_(config.debounce_samples, config.active_low) {
  if (config.forward_line == config.backward_line) {
    throw std::invalid_argument("GPIO inputs: forward and backward use the same line " +
                                std::to_string(config.forward_line) + " of chip '" + config.chip +
                                "'");
  }
  if (config.hoist_buttons) {
    const unsigned lines[] = {config.forward_line, config.backward_line, config.hoist_up_line,
                              config.hoist_down_line};
    for (int i = 2; i < 4; ++i) {
      for (int j = 0; j < i; ++j) {
        if (lines[i] == lines[j]) {
          throw std::invalid_argument(std::string("GPIO inputs: the hoist's ") +
                                      (i == 2 ? "up" : "down") + " button uses line " +
                                      std::to_string(lines[i]) + " of chip '" + config.chip +
                                      "', which another button uses");
        }
      }
    }
  }
  chip_ = gpiod_chip_open_by_name(config.chip.c_str());
  if (chip_ == nullptr) {
    throw std::runtime_error("GPIO inputs: cannot open chip '" + config.chip +
                             "': " + std::strerror(errno));
  }
  auto request = [&](unsigned offset, const char* what) {
    gpiod_line* line = gpiod_chip_get_line(chip_, offset);
    if (line == nullptr || gpiod_line_request_input(line, config_.consumer.c_str()) != 0) {
      const std::string err = std::strerror(errno);
      gpiod_chip_close(chip_);  // releases lines already requested
      chip_ = nullptr;
      throw std::runtime_error("GPIO inputs: cannot request " + std::string(what) + " line " +
                               std::to_string(offset) + " of chip '" + config_.chip +
                               "' as input: " + err);
    }
    return line;
  };
  forward_ = request(config.forward_line, "forward button");
  backward_ = request(config.backward_line, "backward button");
  if (config.hoist_buttons) {
    hoist_up_ = request(config.hoist_up_line, "hoist up button");
    hoist_down_ = request(config.hoist_down_line, "hoist down button");
  }
}

GpioInputs::~GpioInputs() {
  if (chip_ != nullptr) gpiod_chip_close(chip_);
}

ButtonState GpioInputs::update(std::uint64_t /*now_ns*/) {
  if (health_ == InputHealth::kLinesLost) return {};
  int err = 0;
  const int f = gpiod_line_get_value(forward_);
  if (f < 0) err = errno;
  const int b = gpiod_line_get_value(backward_);
  if (b < 0 && err == 0) err = errno;
  int up = 0, down = 0;
  if (hoist_up_ != nullptr) {
    up = gpiod_line_get_value(hoist_up_);
    if (up < 0 && err == 0) err = errno;
    down = gpiod_line_get_value(hoist_down_);
    if (down < 0 && err == 0) err = errno;
  }
  if (f < 0 || b < 0 || up < 0 || down < 0) {
    ++read_errors_;
    // The kernel answers ENODEV on a line handle whose chip was removed (gpiolib-cdev).
    health_ = err == ENODEV ? InputHealth::kLinesLost : InputHealth::kReadError;
    decoder_.reset();
    hoist_decoder_.reset();
    return {};
  }
  health_ = InputHealth::kOk;
  ButtonState s = decoder_.update(f != 0, b != 0);
  if (hoist_up_ != nullptr) {
    const ButtonState h = hoist_decoder_.update(up != 0, down != 0);
    s.hoist_up = h.forward;
    s.hoist_down = h.backward;
  }
  return s;
}

}  // namespace antisway::drivers
