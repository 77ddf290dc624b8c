#include "common/rt/rt_thread.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <time.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace antisway::rt {
namespace {

int real_lock_all_memory() { return mlockall(MCL_CURRENT | MCL_FUTURE) == 0 ? 0 : errno; }

// Room left below the caller's frame on this thread's stack, or 0 if unknown.
std::size_t stack_room_bytes() {
  pthread_attr_t attr;
  if (pthread_getattr_np(pthread_self(), &attr) != 0) return 0;
  void* base = nullptr;
  std::size_t size = 0;
  const int rc = pthread_attr_getstack(&attr, &base, &size);
  pthread_attr_destroy(&attr);
  if (rc != 0) return 0;
  const char marker = 0;
  const auto here = reinterpret_cast<std::uintptr_t>(&marker);
  const auto bottom = reinterpret_cast<std::uintptr_t>(base);
  return here > bottom ? here - bottom : 0;
}

// Kept out of line so the touched frame is released on return; the pages stay mapped (and, after
// mlockall, locked), so the loop takes no stack page faults later.
[[gnu::noinline]] void touch_stack(std::size_t bytes) {
  volatile unsigned char* area = static_cast<volatile unsigned char*>(__builtin_alloca(bytes));
  for (std::size_t i = 0; i < bytes; i += 4096) area[i] = 0;
  area[bytes - 1] = 0;
}

int real_prefault_stack(std::size_t kib) {
  if (kib == 0) return 0;
  const std::size_t bytes = kib * 1024;
  constexpr std::size_t kSafetyMargin = 64 * 1024;  // for the frames of whatever runs next
  const std::size_t room = stack_room_bytes();
  if (room == 0 || bytes + kSafetyMargin > room) return ERANGE;
  touch_stack(bytes);
  return 0;
}

int real_set_fifo_priority(int priority) {
  if (priority < sched_get_priority_min(SCHED_FIFO) ||
      priority > sched_get_priority_max(SCHED_FIFO))
    return EINVAL;
  sched_param param{};
  param.sched_priority = priority;
  return pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
}

int real_pin_to_cpu(int cpu) {
  if (cpu < 0 || cpu >= CPU_SETSIZE) return EINVAL;
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  return pthread_setaffinity_np(pthread_self(), sizeof set, &set);
}

int real_set_timer_slack_ns(unsigned long ns) {
  return prctl(PR_SET_TIMERSLACK, ns, 0, 0, 0) == 0 ? 0 : errno;
}

const char* errno_name(int error) {
  const char* name = strerrorname_np(error);
  return name ? name : "unknown error";
}

std::string refusal(int error) {
  return (error == EPERM || error == EACCES)
             ? "not permitted (" + std::string(errno_name(error)) + ")"
             : "failed (" + errno_text(error) + ")";
}

std::string warning_for(const RtStepResult& r, int step_kind, const RtSettings& s) {
  switch (step_kind) {
    case 0:
      if (r.error == ENOMEM) {
        return "memory locking failed (ENOMEM: locked-memory limit too low, raise LimitMEMLOCK): "
               "page faults may delay the loop";
      }
      return "memory locking " + refusal(r.error) + ": page faults may delay the loop";
    case 1:
      if (r.error == ERANGE) {
        return "stack pre-fault of " + std::to_string(s.prefault_stack_kib) +
               " KiB skipped (larger than the thread's stack): first deep calls may page-fault";
      }
      return "stack pre-fault " + refusal(r.error);
    case 2:
      return "timer slack of " + std::to_string(s.timer_slack_ns) + " ns " + refusal(r.error) +
             ": wake-ups may be up to 50 us late";
    case 3:
      return "pinning to CPU " + std::to_string(s.cpu) + " " + refusal(r.error) +
             ": running on any CPU";
    default:
      return "real-time scheduling " + refusal(r.error) + ": running best-effort";
  }
}

}  // namespace

std::string errno_text(int error) {
  char buffer[128];
  return std::string(errno_name(error)) + " (" + strerror_r(error, buffer, sizeof buffer) + ")";
}

std::string RtStepResult::message() const {
  return step + ": " + (ok() ? std::string("ok") : errno_text(error));
}

RtStepResult lock_memory() {
  return {"mlockall(MCL_CURRENT | MCL_FUTURE)", real_lock_all_memory()};
}
RtStepResult prefault_stack(std::size_t kib) {
  return {"pre-fault " + std::to_string(kib) + " KiB of stack", real_prefault_stack(kib)};
}
RtStepResult set_fifo_priority(int priority) {
  return {"SCHED_FIFO priority " + std::to_string(priority), real_set_fifo_priority(priority)};
}
RtStepResult pin_to_cpu(int cpu) {
  return {"pin to CPU " + std::to_string(cpu), real_pin_to_cpu(cpu)};
}
RtStepResult set_timer_slack_ns(unsigned long ns) {
  return {"timer slack " + std::to_string(ns) + " ns", real_set_timer_slack_ns(ns)};
}

const RtSystem& RtSystem::real() noexcept {
  static const RtSystem system{real_lock_all_memory, real_prefault_stack, real_set_fifo_priority,
                               real_pin_to_cpu, real_set_timer_slack_ns};
  return system;
}

std::string RtSetupReport::one_line() const {
  std::string line;
  for (const std::string& w : warnings) {
    if (!line.empty()) line += "; ";
    line += w;
  }
  return line;
}

RtSetupReport apply_rt_settings(const RtSettings& s, const RtSystem& system) {
  RtSetupReport report;
  auto run = [&](int kind, std::string step, int error) {
    RtStepResult r{std::move(step), error};
    if (!r.ok()) report.warnings.push_back(warning_for(r, kind, s));
    report.steps.push_back(std::move(r));
    return error == 0;
  };
  if (s.lock_memory) {
    report.memory_locked = run(0, "mlockall(MCL_CURRENT | MCL_FUTURE)", system.lock_all_memory());
  }
  if (s.prefault_stack_kib > 0) {
    run(1, "pre-fault " + std::to_string(s.prefault_stack_kib) + " KiB of stack",
        system.prefault_stack(s.prefault_stack_kib));
  }
  if (s.timer_slack_ns > 0) {
    run(2, "timer slack " + std::to_string(s.timer_slack_ns) + " ns",
        system.set_timer_slack_ns(s.timer_slack_ns));
  }
  if (s.cpu >= 0) run(3, "pin to CPU " + std::to_string(s.cpu), system.pin_to_cpu(s.cpu));
  if (s.fifo_priority > 0) {
    report.realtime_scheduling = run(4, "SCHED_FIFO priority " + std::to_string(s.fifo_priority),
                                     system.set_fifo_priority(s.fifo_priority));
  }
  return report;
}

// ---------------------------------------------------------------------------------------------

std::int64_t MonotonicTickClock::now_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

void MonotonicTickClock::sleep_until_ns(std::int64_t deadline_ns) noexcept {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(deadline_ns / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(deadline_ns % 1'000'000'000);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

MonotonicTickClock& monotonic_tick_clock() noexcept {
  static MonotonicTickClock clock;
  return clock;
}

PeriodicTimer::PeriodicTimer(std::int64_t period_ns, TickClock& clock, OverrunPolicy policy)
    : period_ns_(period_ns), clock_(clock), policy_(policy) {
  if (period_ns <= 0) {
    throw std::invalid_argument("PeriodicTimer: period must be positive, got " +
                                std::to_string(period_ns) + " ns");
  }
}

void PeriodicTimer::start() noexcept { start_at(clock_.now_ns() + period_ns_); }

void PeriodicTimer::start_at(std::int64_t first_deadline_ns) noexcept {
  started_ = true;
  next_deadline_ns_ = first_deadline_ns;
  next_index_ = 0;
}

Tick PeriodicTimer::wait() noexcept {
  if (!started_) start();
  Tick tick;
  tick.index = next_index_;
  tick.deadline_ns = next_deadline_ns_;
  clock_.sleep_until_ns(tick.deadline_ns);
  tick.woke_ns = clock_.now_ns();
  tick.latency_ns = tick.woke_ns - tick.deadline_ns;
  if (tick.latency_ns >= period_ns_) {
    tick.missed_periods = static_cast<std::uint64_t>(tick.latency_ns / period_ns_);
    ++overruns_;
  }
  ++ticks_;
  // The grid point this tick stands for: its own deadline, or under kSkipMissed the latest grid
  // point already passed, so the next deadline is in the future again.
  std::int64_t anchor_ns = tick.deadline_ns;
  std::uint64_t anchor_index = tick.index;
  if (tick.overrun() && policy_ == OverrunPolicy::kSkipMissed) {
    anchor_ns += static_cast<std::int64_t>(tick.missed_periods) * period_ns_;
    anchor_index += tick.missed_periods;
    skipped_periods_ += tick.missed_periods;
  }
  next_deadline_ns_ = anchor_ns + period_ns_;
  next_index_ = anchor_index + 1;
  return tick;
}

}  // namespace antisway::rt
