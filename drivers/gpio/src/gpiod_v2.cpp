// libgpiod v2 (2.x): chips found by scanning /dev for gpiochips and matching the label, lines by
// name, requests through line settings/configs. Active-low is applied here (as in v1), and line
// sequence numbers reveal edges the kernel dropped.
#include <dirent.h>
#include <gpiod.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

#include "gpiod_internal.hpp"

namespace levelscan::gpio {
namespace {

gpiod_line_edge edge_detection_for(EdgeSelect physical) {
  switch (physical) {
    case EdgeSelect::kRising:
      return GPIOD_LINE_EDGE_RISING;
    case EdgeSelect::kFalling:
      return GPIOD_LINE_EDGE_FALLING;
    case EdgeSelect::kBoth:
      break;
  }
  return GPIOD_LINE_EDGE_BOTH;
}

/// True when the open chip's label is `label`.
bool chip_has_label(gpiod_chip* chip, const char* label) {
  gpiod_chip_info* info = gpiod_chip_get_info(chip);
  if (info == nullptr) return false;
  const char* l = gpiod_chip_info_get_label(info);
  const bool match = l != nullptr && std::strcmp(l, label) == 0;
  gpiod_chip_info_free(info);
  return match;
}

/// Opens the first /dev/gpiochip* labelled `label`.
Status open_chip(const char* label, gpiod_chip*& chip, OpenError* why) {
  chip = nullptr;
  DIR* dev = opendir("/dev");
  if (dev == nullptr) {
    return detail::fail(why, Status::kUnavailable, "cannot list /dev", label, nullptr, errno);
  }
  int open_errno = 0;
  while (const dirent* entry = readdir(dev)) {
    if (std::strncmp(entry->d_name, "gpiochip", 8) != 0) continue;
    char path[300];
    std::snprintf(path, sizeof path, "/dev/%s", entry->d_name);
    if (!gpiod_is_gpiochip_device(path)) continue;
    gpiod_chip* c = gpiod_chip_open(path);
    if (c == nullptr) {
      open_errno = errno;
      continue;
    }
    if (chip_has_label(c, label)) {
      chip = c;
      break;
    }
    gpiod_chip_close(c);
  }
  closedir(dev);
  if (chip != nullptr) return Status::kOk;
  if (open_errno != 0 && open_errno != ENOENT) {
    return detail::fail(why, Status::kUnavailable,
                        "no openable GPIO chip with this label (some chips could not be opened)",
                        label, nullptr, open_errno);
  }
  return detail::fail(why, Status::kNotFound,
                      "no GPIO chip with this label (is its driver or gpio-sim loaded?)", label,
                      nullptr, ENOENT);
}

/// Finds line `name` on `chip` and checks that nobody else holds it.
Status find_free_line(gpiod_chip* chip, const char* label, const char* name, unsigned& offset,
                      OpenError* why) {
  errno = 0;
  const int o = gpiod_chip_get_line_offset_from_name(chip, name);
  if (o < 0) return detail::fail_line_lookup(why, label, name, errno);
  offset = static_cast<unsigned>(o);
  gpiod_line_info* info = gpiod_chip_get_line_info(chip, offset);
  if (info == nullptr) {
    return detail::fail(why, Status::kUnavailable, "cannot read line info", label, name, errno);
  }
  Status s = Status::kOk;
  if (gpiod_line_info_is_used(info)) {
    s = detail::fail_line_in_use(why, label, name, gpiod_line_info_get_consumer(info));
  }
  gpiod_line_info_free(info);
  return s;
}

/// Owns the temporary configuration objects of one request.
struct RequestConfig {
  gpiod_line_settings* settings = gpiod_line_settings_new();
  gpiod_line_config* lines = gpiod_line_config_new();
  gpiod_request_config* request = gpiod_request_config_new();
  RequestConfig() = default;
  RequestConfig(const RequestConfig&) = delete;
  RequestConfig& operator=(const RequestConfig&) = delete;
  ~RequestConfig() {
    gpiod_request_config_free(request);
    gpiod_line_config_free(lines);
    gpiod_line_settings_free(settings);
  }
  bool ok() const { return settings != nullptr && lines != nullptr && request != nullptr; }
};

}  // namespace

int gpiod_api_version() { return 2; }

void GpiodTriggerInput::release() {
  if (request_ != nullptr) gpiod_line_request_release(request_);
  if (events_ != nullptr) gpiod_edge_event_buffer_free(events_);
  if (chip_ != nullptr) gpiod_chip_close(chip_);
  request_ = nullptr;
  events_ = nullptr;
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
  LEVELSCAN_TRY(find_free_line(in.chip_, label, name, in.offset_, why));

  RequestConfig cfg;
  if (!cfg.ok()) {
    return detail::fail(why, Status::kResourceExhausted, "out of memory for the request", label,
                        name, ENOMEM);
  }
  gpiod_line_settings_set_direction(cfg.settings, GPIOD_LINE_DIRECTION_INPUT);
  gpiod_line_settings_set_edge_detection(
      cfg.settings,
      edge_detection_for(physical_edges(options.config.edges, options.config.active_low)));
  gpiod_request_config_set_consumer(cfg.request, detail::consumer_or_default(options.consumer));
  const unsigned int offset = in.offset_;
  if (gpiod_line_config_add_line_settings(cfg.lines, &offset, 1, cfg.settings) != 0) {
    return detail::fail(why, Status::kUnavailable, "line config failed", label, name, errno);
  }
  in.request_ = gpiod_chip_request_lines(in.chip_, cfg.request, cfg.lines);
  if (in.request_ == nullptr) {
    return detail::fail(why, Status::kUnavailable, "edge-event request failed", label, name, errno);
  }
  gpiod_chip_close(in.chip_);  // a v2 request lives on without its chip
  in.chip_ = nullptr;
  in.events_ = gpiod_edge_event_buffer_new(1);
  if (in.events_ == nullptr) {
    return detail::fail(why, Status::kResourceExhausted, "out of memory for the event buffer",
                        label, name, ENOMEM);
  }
  const int fd = gpiod_line_request_get_fd(in.request_);
  if (const int e = detail::set_nonblocking(fd); e != 0) {
    return detail::fail(why, Status::kUnavailable, "cannot make the event fd non-blocking", label,
                        name, e);
  }
  in.event_fd_ = fd;
  return in;
}

Status GpiodTriggerInput::do_read_event(GpioEdgeEvent& out) {
  if (event_fd_ < 0) return Status::kUnavailable;
  const int n = gpiod_line_request_read_edge_events(request_, events_, 1);
  if (n < 0) {
    const int e = errno;
    if (e == EAGAIN || e == EINTR) return Status::kWouldBlock;
    set_last_error("reading the trigger's edge event failed", e);
    return Status::kUnavailable;
  }
  if (n == 0) return Status::kWouldBlock;
  gpiod_edge_event* ev = gpiod_edge_event_buffer_get_event(events_, 0);
  const Edge physical = gpiod_edge_event_get_event_type(ev) == GPIOD_EDGE_EVENT_RISING_EDGE
                            ? Edge::kRising
                            : Edge::kFalling;
  out.edge = logical_edge(physical, config_.active_low);
  const std::uint64_t seqno = gpiod_edge_event_get_line_seqno(ev);
  if (last_seqno_ != 0 && seqno > last_seqno_ + 1) {
    mutable_counters().dropped += seqno - last_seqno_ - 1;
  }
  last_seqno_ = seqno;
  last_t_us_ = map_event_time_us(gpiod_edge_event_get_timestamp_ns(ev), detail::monotonic_now_ns(),
                                 clock_->now_us(), last_t_us_);
  out.t_us = last_t_us_;
  return Status::kOk;
}

Status GpiodTriggerInput::do_read_level(bool& active) {
  if (request_ == nullptr) return Status::kUnavailable;
  const gpiod_line_value v = gpiod_line_request_get_value(request_, offset_);
  if (v == GPIOD_LINE_VALUE_ERROR) {
    set_last_error("reading the trigger level failed", errno);
    return Status::kUnavailable;
  }
  active = (v == GPIOD_LINE_VALUE_ACTIVE) != config_.active_low;
  return Status::kOk;
}

void GpiodStatusOutput::release() {
  if (request_ != nullptr) gpiod_line_request_release(request_);
  if (chip_ != nullptr) gpiod_chip_close(chip_);
  request_ = nullptr;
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
  LEVELSCAN_TRY(open_chip(label, out.chip_, why));
  LEVELSCAN_TRY(find_free_line(out.chip_, label, options.busy_line, out.busy_offset_, why));
  if (out.two_lines_) {
    LEVELSCAN_TRY(find_free_line(out.chip_, label, options.ready_line, out.ready_offset_, why));
  }
  RequestConfig cfg;
  if (!cfg.ok()) {
    return detail::fail(why, Status::kResourceExhausted, "out of memory for the request", label,
                        options.busy_line, ENOMEM);
  }
  gpiod_line_settings_set_direction(cfg.settings, GPIOD_LINE_DIRECTION_OUTPUT);
  gpiod_line_settings_set_output_value(
      cfg.settings, options.active_low ? GPIOD_LINE_VALUE_ACTIVE : GPIOD_LINE_VALUE_INACTIVE);
  gpiod_request_config_set_consumer(cfg.request, detail::consumer_or_default(options.consumer));
  const unsigned int offsets[2] = {out.busy_offset_, out.ready_offset_};
  if (gpiod_line_config_add_line_settings(cfg.lines, offsets, out.two_lines_ ? 2 : 1,
                                          cfg.settings) != 0) {
    return detail::fail(why, Status::kUnavailable, "line config failed", label, options.busy_line,
                        errno);
  }
  out.request_ = gpiod_chip_request_lines(out.chip_, cfg.request, cfg.lines);
  if (out.request_ == nullptr) {
    return detail::fail(why, Status::kUnavailable, "output request failed", label,
                        options.busy_line, errno);
  }
  gpiod_chip_close(out.chip_);
  out.chip_ = nullptr;
  out.open_ = true;
  return out;
}

Status GpiodStatusOutput::do_write(StatusLevel, StatusLines lines) {
  if (!open_) return Status::kUnavailable;
  auto value = [this](bool logical) {
    return logical != active_low_ ? GPIOD_LINE_VALUE_ACTIVE : GPIOD_LINE_VALUE_INACTIVE;
  };
  if (gpiod_line_request_set_value(request_, busy_offset_, value(lines.busy)) != 0) {
    set_last_error("setting the busy line failed", errno);
    return Status::kUnavailable;
  }
  if (two_lines_ &&
      gpiod_line_request_set_value(request_, ready_offset_, value(lines.ready)) != 0) {
    set_last_error("setting the ready line failed", errno);
    return Status::kUnavailable;
  }
  return Status::kOk;
}

}  // namespace levelscan::gpio
