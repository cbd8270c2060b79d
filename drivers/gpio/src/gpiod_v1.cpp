// libgpiod v1 (1.6.x, Debian bookworm): chips by label, lines by name, the GPIO chardev uAPI v1
// (the kernel needs CONFIG_GPIO_CDEV_V1). Active-low is applied here, not by the kernel, so the
// same pure edge helpers decide both this backend and the fakes.
#include <gpiod.h>

#include <cerrno>

#include "gpiod_internal.hpp"

namespace levelscan::gpio {
namespace {

int request_type_for(EdgeSelect physical) {
  switch (physical) {
    case EdgeSelect::kRising:
      return GPIOD_LINE_REQUEST_EVENT_RISING_EDGE;
    case EdgeSelect::kFalling:
      return GPIOD_LINE_REQUEST_EVENT_FALLING_EDGE;
    case EdgeSelect::kBoth:
      break;
  }
  return GPIOD_LINE_REQUEST_EVENT_BOTH_EDGES;
}

/// Opens the chip labelled `label`; kNotFound when none is, with the reason in `why`.
Status open_chip(const char* label, gpiod_chip*& chip, OpenError* why) {
  errno = 0;
  chip = gpiod_chip_open_by_label(label);
  if (chip != nullptr) return Status::kOk;
  const int e = errno != 0 ? errno : ENOENT;
  const char* what = e == ENOENT
                         ? "no GPIO chip with this label (is its driver or gpio-sim loaded?)"
                         : "cannot open the GPIO chips";
  return detail::fail(why, detail::classify_errno(e), what, label, nullptr, e);
}

/// Finds line `name` on `chip` and checks that nobody else holds it.
Status find_free_line(gpiod_chip* chip, const char* label, const char* name, gpiod_line*& line,
                      OpenError* why) {
  errno = 0;
  line = gpiod_chip_find_line(chip, name);
  if (line == nullptr) return detail::fail_line_lookup(why, label, name, errno);
  if (gpiod_line_is_used(line)) {
    return detail::fail_line_in_use(why, label, name, gpiod_line_consumer(line));
  }
  return Status::kOk;
}

/// Finds line `name` on `chip` and requests it as an output showing `idle`.
Status request_output(gpiod_chip* chip, const char* label, const char* name, const char* consumer,
                      int idle, gpiod_line*& line, unsigned& offset, OpenError* why) {
  gpiod_line* l = nullptr;
  LEVELSCAN_TRY(find_free_line(chip, label, name, l, why));
  if (gpiod_line_request_output(l, consumer, idle) != 0) {
    return detail::fail(why, Status::kUnavailable, "output request failed", label, name, errno);
  }
  line = l;
  offset = gpiod_line_offset(l);
  return Status::kOk;
}

}  // namespace

int gpiod_api_version() { return 1; }

void GpiodTriggerInput::release() {
  if (line_ != nullptr) gpiod_line_release(line_);
  if (chip_ != nullptr) gpiod_chip_close(chip_);
  line_ = nullptr;
  chip_ = nullptr;
  event_fd_ = -1;
}

Result<GpiodTriggerInput> GpiodTriggerInput::open(const GpiodTriggerOptions& options,
                                                  OpenError* why) {
  if (why != nullptr) *why = OpenError{};
  LEVELSCAN_TRY(detail::check_names(why, options.chip_label, options.line_name, "trigger"));
  GpiodTriggerInput in;
  in.config_ = options.config;
  in.clock_ = options.clock != nullptr ? options.clock : &detail::default_clock();
  const char* label = options.chip_label;
  const char* name = options.line_name;
  LEVELSCAN_TRY(open_chip(label, in.chip_, why));
  LEVELSCAN_TRY(find_free_line(in.chip_, label, name, in.line_, why));
  in.offset_ = gpiod_line_offset(in.line_);

  gpiod_line_request_config config{};
  config.consumer = detail::consumer_or_default(options.consumer);
  config.request_type =
      request_type_for(physical_edges(options.config.edges, options.config.active_low));
  config.flags = 0;
  if (gpiod_line_request(in.line_, &config, 0) != 0) {
    const int e = errno;
    in.line_ = nullptr;  // not requested: nothing to release but the chip
    return detail::fail(why, Status::kUnavailable, "edge-event request failed", label, name, e);
  }
  const int fd = gpiod_line_event_get_fd(in.line_);
  if (fd < 0) {
    return detail::fail(why, Status::kUnavailable, "no event fd for the line", label, name, errno);
  }
  if (const int e = detail::set_nonblocking(fd); e != 0) {
    return detail::fail(why, Status::kUnavailable, "cannot make the event fd non-blocking", label,
                        name, e);
  }
  in.event_fd_ = fd;
  return in;
}

Status GpiodTriggerInput::do_read_event(GpioEdgeEvent& out) {
  if (event_fd_ < 0) return Status::kUnavailable;
  gpiod_line_event ev{};
  if (gpiod_line_event_read_fd(event_fd_, &ev) != 0) {
    const int e = errno;
    if (e == EAGAIN || e == EINTR) return Status::kWouldBlock;
    set_last_error("reading the trigger's edge event failed", e);
    return Status::kUnavailable;
  }
  const Edge physical =
      ev.event_type == GPIOD_LINE_EVENT_RISING_EDGE ? Edge::kRising : Edge::kFalling;
  out.edge = logical_edge(physical, config_.active_low);
  const auto event_ns = static_cast<std::uint64_t>(ev.ts.tv_sec) * 1000000000u +
                        static_cast<std::uint64_t>(ev.ts.tv_nsec);
  last_t_us_ =
      map_event_time_us(event_ns, detail::monotonic_now_ns(), clock_->now_us(), last_t_us_);
  out.t_us = last_t_us_;
  return Status::kOk;
}

Status GpiodTriggerInput::do_read_level(bool& active) {
  if (line_ == nullptr) return Status::kUnavailable;
  const int v = gpiod_line_get_value(line_);
  if (v < 0) {
    set_last_error("reading the trigger level failed", errno);
    return Status::kUnavailable;
  }
  active = (v != 0) != config_.active_low;
  return Status::kOk;
}

void GpiodStatusOutput::release() {
  if (busy_ != nullptr) gpiod_line_release(busy_);
  if (ready_ != nullptr) gpiod_line_release(ready_);
  if (chip_ != nullptr) gpiod_chip_close(chip_);
  busy_ = ready_ = nullptr;
  chip_ = nullptr;
  open_ = false;
}

Result<GpiodStatusOutput> GpiodStatusOutput::open(const GpiodStatusOptions& options,
                                                  OpenError* why) {
  if (why != nullptr) *why = OpenError{};
  LEVELSCAN_TRY(detail::check_status_names(why, options));
  GpiodStatusOutput out;
  out.two_lines_ = options.ready_line != nullptr;
  out.active_low_ = options.active_low;
  const char* label = options.chip_label;
  const char* consumer = detail::consumer_or_default(options.consumer);
  const int idle = options.active_low ? 1 : 0;
  LEVELSCAN_TRY(open_chip(label, out.chip_, why));
  LEVELSCAN_TRY(request_output(out.chip_, label, options.busy_line, consumer, idle, out.busy_,
                               out.busy_offset_, why));
  if (out.two_lines_) {
    LEVELSCAN_TRY(request_output(out.chip_, label, options.ready_line, consumer, idle, out.ready_,
                                 out.ready_offset_, why));
  }
  out.open_ = true;
  return out;
}

Status GpiodStatusOutput::do_write(StatusLevel, StatusLines lines) {
  if (!open_) return Status::kUnavailable;
  if (gpiod_line_set_value(busy_, lines.busy != active_low_ ? 1 : 0) != 0) {
    set_last_error("setting the busy line failed", errno);
    return Status::kUnavailable;
  }
  if (two_lines_ && gpiod_line_set_value(ready_, lines.ready != active_low_ ? 1 : 0) != 0) {
    set_last_error("setting the ready line failed", errno);
    return Status::kUnavailable;
  }
  return Status::kOk;
}

}  // namespace levelscan::gpio
