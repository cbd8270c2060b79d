#pragma once
/// What a throughput benchmark (bench/, issue 7) needs: a bus that takes every frame, and a
/// function that pushes recorded frames through the App's receive path and says what came out.
#include <cstdint>

#include "levelscan/can/can_bus.hpp"
#include "levelscan/can/fake_can_bus.hpp"
#include "levelscan/core/span.hpp"
#include "levelscan/firmware/app.hpp"

namespace levelscan::firmware {

/// A CanBus that accepts every frame sent (counted) and never receives one: results go nowhere
/// at no cost, so a benchmark times the firmware and not a fake's capture buffer.
class DiscardingCanBus final : public can::CanBus {
 public:
  explicit DiscardingCanBus(bool fd_enabled = true) : fd_enabled_(fd_enabled) {}

 private:
  Status do_send(const bus::CanFrame&) override { return Status::kOk; }
  Status do_receive(bus::CanFrame&, std::uint64_t&) override { return Status::kWouldBlock; }
  int do_poll_fd() const override { return -1; }
  bool do_fd_enabled() const override { return fd_enabled_; }
  Status do_set_filters(Span<const can::CanFilter>) override { return Status::kOk; }
  bool fd_enabled_;
};

/// What feed_frames() did (differences of the App's counters over the call).
struct FeedReport {
  std::uint64_t frames = 0;           ///< frames handled
  std::uint64_t points_analysed = 0;  ///< points of the scans analysed
  std::uint32_t scans_completed = 0;  ///< by the assembler
  std::uint32_t scans_dropped = 0;    ///< by the assembler
  std::uint32_t scans_published = 0;
  std::uint64_t frames_sent = 0;
};

/// Feeds `frames` in order through App::handle_frame (the path step() takes for each received
/// frame), with App::step() after every rx_batch frames and at the end for timers and sending.
/// The App must be started. Allocates nothing.
FeedReport feed_frames(App& app, Span<const can::TimedCanFrame> frames);

}  // namespace levelscan::firmware
