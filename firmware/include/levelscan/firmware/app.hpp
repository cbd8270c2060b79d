#pragma once
/// The firmware application: one scan from CAN frames to CAN results.
///
///   CanBus::receive ─▶ ScanAssembler (fixed buffer) ─▶ ForwardView (workspace sized here)
///        ─▶ Summary, WallResult, DoorResult ×2, PlaneResult/Detail/Extent per plane ─▶ FrameQueue
///        ─▶ CanBus::send;   TriggerInput edges arm or close;   StatusOutput shows the state.
///
/// Everything is allocated in the constructor; step(), handle_frame() and finish() never allocate.
/// Time comes from the injected Clock (the poll loop's, or a replay's ManualClock); an optional
/// stopwatch clock measures processing time and latency. Not thread-safe: one poll loop owns it.
///
/// Status output (gpio::StatusLevel), per scan that will be published:
///   busy   from its ScanStart (or the arming edge, trigger start mode) through the analysis;
///   ready  once its last result frame has left the transmit queue;
///   fault  when it was dropped (or the analysis failed), until the next scan starts;
///   idle   at start-up, and (close mode) after a background analysis awaiting its edge.
/// Broken scans are always reported on the bus (a Summary with scan_dropped and drop_reason),
/// whatever the trigger mode, and counted in the heartbeat.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "levelscan/bus/can_frame.hpp"
#include "levelscan/bus/clock.hpp"
#include "levelscan/can/can_bus.hpp"
#include "levelscan/core/forward_view.hpp"
#include "levelscan/core/status.hpp"
#include "levelscan/firmware/config.hpp"
#include "levelscan/firmware/frame_queue.hpp"
#include "levelscan/gpio/gpio.hpp"
#include "levelscan/protocol/messages.hpp"
#include "levelscan/protocol/scan_assembler.hpp"

namespace levelscan::firmware {

/// Sees every frame the firmware put on the bus, when the bus accepted it (--emit, printouts).
class TxObserver {
 public:
  virtual ~TxObserver() = default;
  /// `frame` was accepted by CanBus::send at `t_us` on the firmware's clock.
  void on_sent(const bus::CanFrame& frame, std::uint64_t t_us) { do_on_sent(frame, t_us); }

 protected:
  TxObserver() = default;
  TxObserver(const TxObserver&) = default;
  TxObserver& operator=(const TxObserver&) = default;

 private:
  virtual void do_on_sent(const bus::CanFrame& frame, std::uint64_t t_us) = 0;
};

/// What the firmware did since start-up (the assembler's and the bus's counters are separate).
struct FirmwareCounters {
  std::uint64_t frames_received = 0;  ///< frames taken from the bus (data and error frames)
  std::uint64_t frames_sent = 0;      ///< frames the bus accepted
  std::uint32_t rx_errors = 0;        ///< receive() failures (bad reads, link down)
  std::uint32_t tx_dropped = 0;       ///< frames lost: queue full, or refused by the bus
  std::uint32_t tx_would_block = 0;   ///< sends deferred until POLLOUT
  std::uint32_t scans_published = 0;  ///< scans whose results were queued
  std::uint32_t scans_reported_dropped = 0;  ///< Summary frames sent for dropped scans
  std::uint32_t scans_ignored = 0;     ///< completed while disarmed (trigger start mode)
  std::uint32_t scans_superseded = 0;  ///< close mode: analysed, then replaced before an edge
  std::uint32_t analyse_errors = 0;    ///< ForwardView failed (Summary carries its status)
  std::uint32_t planes_truncated = 0;  ///< scans whose plane table was not sent whole
  std::uint32_t heartbeats = 0;        ///< heartbeat bursts queued (six pages each)
  std::uint32_t trigger_edges = 0;
  std::uint32_t trigger_idle_edges = 0;  ///< close-mode edges with no new scan to publish
  std::uint32_t trigger_errors = 0;
  std::uint32_t status_errors = 0;
  std::uint64_t points_analysed = 0;
  std::uint32_t last_processing_us = 0, max_processing_us = 0;  ///< ForwardView, per scan
  /// From the scan's completion (close mode: the edge) to its last result frame sent.
  std::uint32_t last_latency_us = 0, max_latency_us = 0;
};

/// What one step() did.
struct StepReport {
  std::uint32_t frames = 0;  ///< frames taken from the bus
  std::uint32_t edges = 0;   ///< trigger edges handled
  std::uint32_t sent = 0;    ///< frames sent
  bool more_rx = false;      ///< the batch limit was hit: call step() again before polling
};

class App {
 public:
  /// Sizes every buffer from `cfg` (the only allocation). `trigger` and `status` may be null:
  /// no trigger runs free, no status output shows nothing. The references must outlive the App.
  App(const FirmwareConfig& cfg, can::CanBus& bus, const bus::Clock& clock,
      gpio::TriggerInput* trigger = nullptr, gpio::StatusOutput* status = nullptr);
  App(const App&) = delete;
  App& operator=(const App&) = delete;

  /// kInvalidArgument when the configuration was refused (see validate()); then start() fails.
  Status config_status() const { return config_status_; }

  /// Sets the bus's receive filters to our input ids, shows idle and queues the first heartbeat
  /// (node_state boot). kInvalidArgument for a bad config, or the filter error.
  Status start();

  /// One pass of the loop: trigger edges, up to rx_batch received frames, timers (scan timeout,
  /// heartbeat), then transmission. Call when any fd is ready or next_deadline_us() has passed.
  StepReport step();

  /// The same handling step() gives one received frame (benchmarks, fuzzing, tests).
  void handle_frame(const bus::CanFrame& frame, std::uint64_t t_us);

  /// Sends one last heartbeat and tries to drain the queue; kWouldBlock if frames remain.
  Status finish();

  /// The earliest clock time step() must run without fd activity (heartbeat due, a scan's
  /// timeout); UINT64_MAX when nothing is scheduled.
  std::uint64_t next_deadline_us() const;
  /// True when frames wait for the bus to accept them: poll for POLLOUT.
  bool wants_pollout() const { return tx_blocked_ && !tx_.empty(); }
  /// Frames waiting in the transmit queue.
  std::size_t tx_pending() const { return tx_.size(); }

  /// Where sent frames are reported (nullptr: nowhere).
  void set_observer(TxObserver* observer) { observer_ = observer; }
  /// The clock processing time and latency are measured on (default: the loop's clock).
  void set_stopwatch(const bus::Clock* stopwatch) { stopwatch_ = stopwatch ? stopwatch : &clock_; }

  const FirmwareCounters& counters() const { return counters_; }
  const protocol::AssemblerCounters& assembler_counters() const { return assembler_.counters(); }
  /// Every counter the heartbeat reports, as of now.
  protocol::HeartbeatCounters heartbeat_counters() const;
  protocol::NodeState node_state() const;
  /// The level the status output is meant to show (also without a status output).
  gpio::StatusLevel status_level() const { return level_; }
  /// Trigger start mode: an edge arrived and its scan has not been published yet.
  bool armed() const { return armed_; }
  /// The last analysis (valid after the first completed, analysed scan).
  const ForwardResult& last_result() const { return result_; }
  Status last_analyse_status() const { return analyse_status_; }
  const ForwardView& forward_view() const { return forward_; }
  /// Bytes of the fixed buffers, allocated once by the constructor.
  struct WorkspaceBytes {
    std::size_t scan_buffer = 0;   ///< the assembler's points, 12 bytes each
    std::size_t forward_view = 0;  ///< ForwardView::workspace_bytes (its LevelScanner included)
    std::size_t tx_queue = 0;      ///< the transmit ring
    std::size_t total() const { return scan_buffer + forward_view + tx_queue; }
  };
  WorkspaceBytes workspace() const;
  std::size_t workspace_bytes() const { return workspace().total(); }
  const FirmwareConfig& config() const { return cfg_; }

 private:
  void on_events(const protocol::AssemblerEvents& events, bool old_publishable,
                 bool new_publishable);
  void on_complete(const protocol::AssemblerEvent& ev);
  void on_dropped(const protocol::AssemblerEvent& ev, bool publishable);
  void on_edge(const gpio::GpioEdgeEvent& ev);
  bool publishable_at(std::uint64_t t_us) const;
  void analyse();
  void publish();
  void push(const bus::CanFrame& frame);
  void queue_heartbeat(protocol::NodeState state);
  void fill_flags(protocol::SummaryFlags& flags);
  void flush(StepReport& report);
  void show(gpio::StatusLevel level);
  void run_timers();

  FirmwareConfig cfg_;
  Status config_status_;
  can::CanBus& bus_;
  const bus::Clock& clock_;
  const bus::Clock* stopwatch_;
  gpio::TriggerInput* trigger_;
  gpio::StatusOutput* status_;
  TxObserver* observer_ = nullptr;

  std::vector<float> xyz_;  // the assembler's buffer (declared before it)
  protocol::ScanAssembler assembler_;
  ForwardView forward_;
  FrameQueue tx_;

  ForwardResult result_{};
  Status analyse_status_ = Status::kOk;
  std::uint16_t result_seq_ = 0;
  bool result_pending_ = false;   // analysed, not yet published (close mode)
  std::uint64_t due_t0_us_ = 0;   // stopwatch time the pending result became due

  bool started_ = false;
  bool scan_publishable_ = false;  // of the scan being received
  bool armed_ = false;
  std::uint64_t armed_t_us_ = 0;
  bool last_dropped_ = false;
  std::uint64_t last_input_t_us_ = 0;
  std::uint64_t next_heartbeat_us_ = 0;
  std::uint8_t alive_counter_ = 0;
  gpio::StatusLevel level_ = gpio::StatusLevel::kIdle;

  bool tx_blocked_ = false;
  bool latency_pending_ = false;
  bool ready_on_flush_ = false;     // show ready once the latency mark is passed
  std::uint64_t latency_mark_ = 0;  // tx_.popped() value once the scan's last frame is out
  std::uint64_t latency_t0_us_ = 0;

  std::uint64_t error_frames_seen_ = 0;  // bus counters at the previous Summary
  std::uint64_t overflows_seen_ = 0;
  FirmwareCounters counters_{};
};

}  // namespace levelscan::firmware
