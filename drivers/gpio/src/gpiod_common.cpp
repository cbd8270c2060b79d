#include <fcntl.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <ctime>

#include "gpiod_internal.hpp"

namespace levelscan::gpio {
namespace detail {
namespace {

class MonotonicClock final : public bus::Clock {
  std::uint64_t do_now_us() const override { return monotonic_now_ns() / 1000u; }
};

const MonotonicClock kMonotonicClock;

const char* or_empty(const char* s) { return s != nullptr ? s : ""; }

}  // namespace

std::uint64_t monotonic_now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1000000000u +
         static_cast<std::uint64_t>(ts.tv_nsec);
}

const bus::Clock& default_clock() { return kMonotonicClock; }

void format_error(std::array<char, 192>& buf, const char* what, const char* chip, const char* line,
                  int err) {
  char where[96] = "";
  if (chip != nullptr && line != nullptr) {
    std::snprintf(where, sizeof where, "chip '%s' line '%s': ", chip, line);
  } else if (chip != nullptr) {
    std::snprintf(where, sizeof where, "chip '%s': ", chip);
  }
  if (err != 0) {
    std::snprintf(buf.data(), buf.size(), "%s%s: %s (errno %d)", where, what, std::strerror(err),
                  err);
  } else {
    std::snprintf(buf.data(), buf.size(), "%s%s", where, what);
  }
}

Status fail(OpenError* why, Status status, const char* what, const char* chip, const char* line,
            int err) {
  if (why != nullptr) {
    why->sys_errno = err;
    format_error(why->text, what, chip, line, err);
  }
  return status;
}

Status classify_errno(int err) {
  switch (err) {
    case ENOENT:
    case ENODEV:
    case ENXIO:
      return Status::kNotFound;
    default:
      return Status::kUnavailable;
  }
}

int set_nonblocking(int fd) {
  const int flags = fcntl(fd, F_GETFL);
  if (flags < 0 || fcntl(fd, F_SETFL, flags | O_NONBLOCK) != 0) return errno;
  return 0;
}

Status check_names(OpenError* why, const char* chip_label, const char* line_name,
                   const char* role) {
  if (chip_label == nullptr || chip_label[0] == '\0') {
    return fail(why, Status::kInvalidArgument, "no GPIO chip label given", nullptr, nullptr, 0);
  }
  if (line_name == nullptr || line_name[0] == '\0') {
    char what[64];
    std::snprintf(what, sizeof what, "no %s line name given", or_empty(role));
    return fail(why, Status::kInvalidArgument, what, chip_label, nullptr, 0);
  }
  return Status::kOk;
}

Status check_status_names(OpenError* why, const GpiodStatusOptions& options) {
  LEVELSCAN_TRY(check_names(why, options.chip_label, options.busy_line, "busy"));
  if (options.ready_line != nullptr && options.ready_line[0] == '\0') {
    return fail(why, Status::kInvalidArgument, "empty ready line name", options.chip_label,
                nullptr, 0);
  }
  if (options.ready_line != nullptr && std::strcmp(options.ready_line, options.busy_line) == 0) {
    return fail(why, Status::kInvalidArgument, "busy and ready are the same line",
                options.chip_label, options.ready_line, 0);
  }
  return Status::kOk;
}

const char* consumer_or_default(const char* consumer) {
  return consumer != nullptr ? consumer : "levelscan";
}

Status fail_line_lookup(OpenError* why, const char* chip, const char* line, int err) {
  const int e = err != 0 ? err : ENOENT;
  return fail(why, classify_errno(e),
              e == ENOENT ? "no line with this name on the chip" : "line lookup failed", chip, line,
              e);
}

Status fail_line_in_use(OpenError* why, const char* chip, const char* line, const char* user) {
  char what[96];
  std::snprintf(what, sizeof what, "line already in use by '%s'", user != nullptr ? user : "?");
  return fail(why, Status::kUnavailable, what, chip, line, EBUSY);
}

}  // namespace detail

std::uint64_t map_event_time_us(std::uint64_t event_ns, std::uint64_t mono_now_ns,
                                std::uint64_t clock_now_us, std::uint64_t last_us) {
  const std::uint64_t age_us = mono_now_ns > event_ns ? (mono_now_ns - event_ns) / 1000u : 0;
  const std::uint64_t t_us = clock_now_us > age_us ? clock_now_us - age_us : 0;
  return t_us > last_us ? t_us : last_us;
}

GpiodTriggerInput::~GpiodTriggerInput() { release(); }

GpiodTriggerInput::GpiodTriggerInput(GpiodTriggerInput&& other) noexcept : TriggerInput(other) {
  take(other);
}

GpiodTriggerInput& GpiodTriggerInput::operator=(GpiodTriggerInput&& other) noexcept {
  if (this != &other) {
    release();
    TriggerInput::operator=(other);
    take(other);
  }
  return *this;
}

void GpiodTriggerInput::take(GpiodTriggerInput& other) {
  chip_ = other.chip_;
  line_ = other.line_;
  request_ = other.request_;
  events_ = other.events_;
  event_fd_ = other.event_fd_;
  offset_ = other.offset_;
  config_ = other.config_;
  clock_ = other.clock_;
  last_t_us_ = other.last_t_us_;
  last_seqno_ = other.last_seqno_;
  last_error_ = other.last_error_;
  other.chip_ = nullptr;
  other.line_ = nullptr;
  other.request_ = nullptr;
  other.events_ = nullptr;
  other.event_fd_ = -1;
}

void GpiodTriggerInput::set_last_error(const char* what, int err) {
  detail::format_error(last_error_, what, nullptr, nullptr, err);
}

GpiodStatusOutput::~GpiodStatusOutput() { release(); }

GpiodStatusOutput::GpiodStatusOutput(GpiodStatusOutput&& other) noexcept : StatusOutput(other) {
  take(other);
}

GpiodStatusOutput& GpiodStatusOutput::operator=(GpiodStatusOutput&& other) noexcept {
  if (this != &other) {
    release();
    StatusOutput::operator=(other);
    take(other);
  }
  return *this;
}

void GpiodStatusOutput::take(GpiodStatusOutput& other) {
  chip_ = other.chip_;
  busy_ = other.busy_;
  ready_ = other.ready_;
  request_ = other.request_;
  open_ = other.open_;
  two_lines_ = other.two_lines_;
  active_low_ = other.active_low_;
  busy_offset_ = other.busy_offset_;
  ready_offset_ = other.ready_offset_;
  last_error_ = other.last_error_;
  other.chip_ = nullptr;
  other.busy_ = nullptr;
  other.ready_ = nullptr;
  other.request_ = nullptr;
  other.open_ = false;
}

void GpiodStatusOutput::set_last_error(const char* what, int err) {
  detail::format_error(last_error_, what, nullptr, nullptr, err);
}

}  // namespace levelscan::gpio
