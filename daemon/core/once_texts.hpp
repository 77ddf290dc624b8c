#pragma once
// Reasons composed while the loop runs (a drive's statusword in the text) for CoreEvent::reason
// and Supervisor::last_reason(), which other threads read at any later time: each text is written
// once into a slot of its own and never changed, so a reader can never see it change under it.
// Once every slot is used the caller's fallback (a string literal) stands in. Fixed capacity, no
// allocation: the loop may compose.

#include <array>
#include <cstddef>

namespace antisway::core {

template <std::size_t kSlots, std::size_t kLength>
class OnceTexts {
 public:
  // `write(char* out, std::size_t size)` fills the next free slot (truncating is its business),
  // which is returned; `fallback` when none is left.
  template <typename Write>
  const char* compose(const char* fallback, Write&& write) {
    if (used_ == kSlots) return fallback;
    char* slot = slots_[used_++].data();
    write(slot, kLength);
    slot[kLength - 1] = '\0';
    return slot;
  }
  std::size_t used() const { return used_; }

 private:
  std::array<std::array<char, kLength>, kSlots> slots_{};
  std::size_t used_ = 0;
};

}  // namespace antisway::core
