#pragma once
// Shared by the libgpiod v1 and v2 implementations of gpiod.hpp; not installed.
#include <array>
#include <cstdint>

#include "levelscan/bus/clock.hpp"
#include "levelscan/gpio/gpiod.hpp"

namespace levelscan::gpio::detail {

/// CLOCK_MONOTONIC now, in nanoseconds: the clock of libgpiod's event timestamps.
std::uint64_t monotonic_now_ns();

/// The clock used when the caller injects none (CLOCK_MONOTONIC).
const bus::Clock& default_clock();

/// "chip 'label' line 'name': what: strerror (errno N)" into `buf`.
void format_error(std::array<char, 192>& buf, const char* what, const char* chip, const char* line,
                  int err);

/// Fills `why` (when given) and returns `status`.
Status fail(OpenError* why, Status status, const char* what, const char* chip, const char* line,
            int err);

/// Status for an errno from a chip/line lookup or request: ENOENT/ENODEV/ENXIO -> kNotFound,
/// anything else (EBUSY, EACCES, ENOTTY...) -> kUnavailable.
Status classify_errno(int err);

/// Sets O_NONBLOCK on `fd`; returns 0 or errno.
int set_nonblocking(int fd);

/// Checks the names every open needs; kOk or kInvalidArgument (with `why` filled).
Status check_names(OpenError* why, const char* chip_label, const char* line_name, const char* role);

/// Checks a status output's names: chip and busy line given, the ready line (when given) neither
/// empty nor the busy line; kOk or kInvalidArgument (with `why` filled).
Status check_status_names(OpenError* why, const GpiodStatusOptions& options);

/// The user name a request shows in gpioinfo: `consumer`, or "levelscan" for none.
const char* consumer_or_default(const char* consumer);

/// Line `line` not found on chip `chip`: `err` from the lookup (0: taken as ENOENT) classified,
/// with `why` saying whether the line is missing or the lookup failed.
Status fail_line_lookup(OpenError* why, const char* chip, const char* line, int err);

/// Line `line` already requested by `user` (nullptr: unknown): kUnavailable with EBUSY.
Status fail_line_in_use(OpenError* why, const char* chip, const char* line, const char* user);

}  // namespace levelscan::gpio::detail
