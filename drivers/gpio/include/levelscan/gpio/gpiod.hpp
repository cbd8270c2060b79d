#pragma once
/// The Linux backend of the GPIO interfaces, on libgpiod. v1 (1.6, Debian bookworm) or v2 is
/// chosen at build time from the installed version; this header is the same for both and does
/// not include <gpiod.h>. Lines are found by chip label and line name, never by number.
/// Factories never throw; nothing allocates after open.
#include <array>
#include <cstdint>

#include "levelscan/bus/clock.hpp"
#include "levelscan/core/status.hpp"
#include "levelscan/gpio/gpio.hpp"

struct gpiod_chip;
struct gpiod_line;
struct gpiod_line_request;
struct gpiod_edge_event_buffer;

namespace levelscan::gpio {

/// The libgpiod major API version this build uses (1 or 2).
int gpiod_api_version();

/// Why an open failed: the errno and a sentence naming the chip/line and the step.
struct OpenError {
  int sys_errno = 0;
  std::array<char, 192> text{};
  /// The message, "" when open succeeded.
  const char* c_str() const { return text.data(); }
};

/// Maps a kernel CLOCK_MONOTONIC event time onto the injected clock: an edge `age` old when
/// read gets `clock_now_us - age`. Never below `last_us`, so events stay in order.
std::uint64_t map_event_time_us(std::uint64_t event_ns, std::uint64_t mono_now_ns,
                                std::uint64_t clock_now_us, std::uint64_t last_us);

/// Where the trigger line is and how to read it.
struct GpiodTriggerOptions {
  const char* chip_label = nullptr;    ///< the gpiochip's label (gpiodetect shows it)
  const char* line_name = nullptr;     ///< the line's name on that chip (gpioinfo shows it)
  TriggerConfig config{};              ///< edges to report, active-low
  const bus::Clock* clock = nullptr;   ///< event times; nullptr uses CLOCK_MONOTONIC
  const char* consumer = "levelscan";  ///< shown as the line's user by gpioinfo
};

/// A trigger input on a GPIO line's edge-event fd. Movable, not copyable.
class GpiodTriggerInput final : public TriggerInput {
 public:
  /// A closed input (every call fails with kUnavailable); use open().
  GpiodTriggerInput() = default;
  ~GpiodTriggerInput() override;
  GpiodTriggerInput(GpiodTriggerInput&& other) noexcept;
  GpiodTriggerInput& operator=(GpiodTriggerInput&& other) noexcept;
  GpiodTriggerInput(const GpiodTriggerInput&) = delete;
  GpiodTriggerInput& operator=(const GpiodTriggerInput&) = delete;

  /// Requests the line for edge events. kInvalidArgument (missing names), kNotFound (no chip
  /// with that label, no line with that name), kUnavailable (line busy, permission, no GPIO
  /// character device support). `why`, when given, says what failed.
  static Result<GpiodTriggerInput> open(const GpiodTriggerOptions& options,
                                        OpenError* why = nullptr);

  /// True after a successful open.
  bool is_open() const { return event_fd_ >= 0; }
  /// The line's offset on its chip (gpio-sim's sim_gpio<offset>).
  unsigned line_offset() const { return offset_; }

 private:
  Status do_read_event(GpioEdgeEvent& out) override;
  Status do_read_level(bool& active) override;
  int do_poll_fd() const override { return event_fd_; }
  const char* do_last_error() const override { return last_error_.data(); }
  void release();
  void take(GpiodTriggerInput& other);
  void set_last_error(const char* what, int err);

  struct gpiod_chip* chip_ = nullptr;                 // v1: owns the line
  struct gpiod_line* line_ = nullptr;                 // v1
  struct gpiod_line_request* request_ = nullptr;      // v2
  struct gpiod_edge_event_buffer* events_ = nullptr;  // v2
  int event_fd_ = -1;
  unsigned offset_ = 0;
  TriggerConfig config_{};
  const bus::Clock* clock_ = nullptr;
  std::uint64_t last_t_us_ = 0;
  std::uint64_t last_seqno_ = 0;  // v2: line sequence numbers reveal dropped events
  std::array<char, 192> last_error_{};
};

/// Where the status lines are.
struct GpiodStatusOptions {
  const char* chip_label = nullptr;  ///< the gpiochip's label
  const char* busy_line = nullptr;   ///< name of the busy line (required)
  const char* ready_line = nullptr;  ///< name of the result-ready line; nullptr: busy only
  bool active_low = false;           ///< both lines are active when electrically low
  const char* consumer = "levelscan";
};

/// A status output on one or two GPIO output lines of one chip. Movable, not copyable.
class GpiodStatusOutput final : public StatusOutput {
 public:
  /// A closed output (every set() fails with kUnavailable); use open().
  GpiodStatusOutput() = default;
  ~GpiodStatusOutput() override;
  GpiodStatusOutput(GpiodStatusOutput&& other) noexcept;
  GpiodStatusOutput& operator=(GpiodStatusOutput&& other) noexcept;
  GpiodStatusOutput(const GpiodStatusOutput&) = delete;
  GpiodStatusOutput& operator=(const GpiodStatusOutput&) = delete;

  /// Requests the lines as outputs showing kIdle. Errors as GpiodTriggerInput::open.
  static Result<GpiodStatusOutput> open(const GpiodStatusOptions& options,
                                        OpenError* why = nullptr);

  /// True after a successful open.
  bool is_open() const { return open_; }
  /// Offsets of the busy and ready lines on their chip (ready: only with has_ready_line()).
  unsigned busy_offset() const { return busy_offset_; }
  unsigned ready_offset() const { return ready_offset_; }

 private:
  Status do_write(StatusLevel level, StatusLines lines) override;
  bool do_has_ready_line() const override { return two_lines_; }
  const char* do_last_error() const override { return last_error_.data(); }
  void release();
  void take(GpiodStatusOutput& other);
  void set_last_error(const char* what, int err);

  struct gpiod_chip* chip_ = nullptr;             // v1: owns the lines
  struct gpiod_line* busy_ = nullptr;             // v1
  struct gpiod_line* ready_ = nullptr;            // v1
  struct gpiod_line_request* request_ = nullptr;  // v2: both lines
  bool open_ = false;
  bool two_lines_ = false;
  bool active_low_ = false;
  unsigned busy_offset_ = 0;
  unsigned ready_offset_ = 0;
  std::array<char, 192> last_error_{};
};

}  // namespace levelscan::gpio
