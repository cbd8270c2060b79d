#include "levelscan/firmware/app.hpp"

#include <algorithm>
#include <limits>

#include "levelscan/protocol/codec.hpp"

namespace levelscan::firmware {
namespace {

constexpr std::uint64_t kNever = std::numeric_limits<std::uint64_t>::max();

/// Room for one scan's results at the configured plane cap, two heartbeat bursts, and slack.
std::size_t tx_capacity(const FirmwareConfig& cfg) {
  return result_frames(cfg.max_published_planes, cfg.plane_details) +
         2u * protocol::kHeartbeatPages + 16u;
}

std::uint32_t clamp_u32(std::uint64_t v) {
  return v > std::numeric_limits<std::uint32_t>::max() ? std::numeric_limits<std::uint32_t>::max()
                                                        : static_cast<std::uint32_t>(v);
}

bool is_input_kind(protocol::MessageKind k) {
  return k == protocol::MessageKind::kScanStart || k == protocol::MessageKind::kScanEnd ||
         k == protocol::MessageKind::kPoints || k == protocol::MessageKind::kPointsFd;
}

}  // namespace

Status validate(const FirmwareConfig& cfg) {
  if (protocol::validate(cfg.protocol) != Status::kOk) return Status::kInvalidArgument;
  if (!cfg.capacities.valid()) return Status::kInvalidArgument;
  if (cfg.scan_timeout_us == 0 || cfg.rx_batch == 0) return Status::kInvalidArgument;
  if (cfg.max_published_planes > kMaxPublishedPlanes) return Status::kInvalidArgument;
  if (validate(cfg.forward.scan) != Status::kOk) return Status::kInvalidArgument;
  return Status::kOk;
}

App::App(const FirmwareConfig& cfg, can::CanBus& bus, const bus::Clock& clock,
         gpio::TriggerInput* trigger, gpio::StatusOutput* status)
    : cfg_(cfg),
      config_status_(validate(cfg)),
      bus_(bus),
      clock_(clock),
      stopwatch_(&clock),
      trigger_(trigger),
      status_(status),
      xyz_(config_status_ == Status::kOk ? 3u * std::size_t{cfg.capacities.max_points} : 3u),
      assembler_(cfg.protocol, xyz_.data(),
                 config_status_ == Status::kOk ? cfg.capacities.max_points : 1u,
                 cfg.scan_timeout_us),
      forward_(config_status_ == Status::kOk ? cfg.capacities : Capacities{1, 1, 1, 1, 1, 1}),
      tx_(tx_capacity(cfg)) {
  if (config_status_ == Status::kOk && assembler_.status() != Status::kOk) {
    config_status_ = assembler_.status();
  }
}

App::WorkspaceBytes App::workspace() const {
  return WorkspaceBytes{xyz_.capacity() * sizeof(float), forward_.workspace_bytes(),
                        tx_.capacity() * sizeof(bus::CanFrame)};
}

Status App::start() {
  LEVELSCAN_TRY(config_status_);
  // Our input ids are offsets 0x00..0x03 of the node's block: one filter with the low two bits
  // free. Error frames bypass filters.
  const std::uint32_t id_mask = cfg_.protocol.extended_ids ? bus::kExtIdMask : bus::kStdIdMask;
  const can::CanFilter input{protocol::message_id(cfg_.protocol, protocol::MessageKind::kScanStart),
                             id_mask & ~0x3u, cfg_.protocol.extended_ids};
  LEVELSCAN_TRY(bus_.set_filters(Span<const can::CanFilter>(&input, 1)));
  started_ = true;
  error_frames_seen_ = bus_.counters().error_frames;
  overflows_seen_ = bus_.counters().rx_dropped_overflow + bus_.counters().controller_rx_overflow;
  if (status_ != nullptr && status_->set(gpio::StatusLevel::kIdle) != Status::kOk) {
    ++counters_.status_errors;
  }
  level_ = gpio::StatusLevel::kIdle;
  if (cfg_.heartbeat_period_us > 0) {
    queue_heartbeat(protocol::NodeState::kBoot);
    next_heartbeat_us_ = clock_.now_us() + cfg_.heartbeat_period_us;
  }
  StepReport ignored;
  flush(ignored);
  return Status::kOk;
}

StepReport App::step() {
  StepReport report;
  if (!started_) return report;
  // Edges first: an edge and the frames after it may be ready in the same poll.
  if (trigger_ != nullptr) {
    for (std::uint32_t i = 0; i < cfg_.rx_batch; ++i) {
      gpio::GpioEdgeEvent ev;
      const Status s = trigger_->read_event(ev);
      if (s == Status::kWouldBlock) break;
      if (s != Status::kOk) {
        ++counters_.trigger_errors;
        break;
      }
      ++report.edges;
      on_edge(ev);
    }
  }
  for (std::uint32_t i = 0; i < cfg_.rx_batch; ++i) {
    bus::CanFrame frame;
    std::uint64_t t_us = 0;
    const Status s = bus_.receive(frame, t_us);
    if (s == Status::kWouldBlock) break;
    if (s == Status::kDataLoss) {  // a bad read, already counted by the bus: go on
      ++counters_.rx_errors;
      continue;
    }
    if (s != Status::kOk) {  // link down (counted, survivable): try again next step
      ++counters_.rx_errors;
      break;
    }
    ++report.frames;
    handle_frame(frame, t_us);
    if (i + 1 == cfg_.rx_batch) report.more_rx = true;
  }
  run_timers();
  flush(report);
  return report;
}

void App::handle_frame(const bus::CanFrame& frame, std::uint64_t t_us) {
  ++counters_.frames_received;
  const protocol::MessageKind kind = protocol::classify(cfg_.protocol, frame);
  if (is_input_kind(kind)) last_input_t_us_ = t_us;
  const bool old_publishable = scan_publishable_;
  const bool new_publishable = publishable_at(t_us);
  const protocol::AssemblerEvents events = assembler_.consume(frame, t_us);
  on_events(events, old_publishable, new_publishable);
  if (kind == protocol::MessageKind::kScanStart && assembler_.receiving()) {
    scan_publishable_ = new_publishable;
    if (scan_publishable_) {
      last_dropped_ = false;
      ready_on_flush_ = false;
      show(gpio::StatusLevel::kBusy);
    }
  }
}

bool App::publishable_at(std::uint64_t t_us) const {
  if (trigger_ == nullptr || cfg_.trigger_action == TriggerAction::kClose) return true;
  return armed_ && armed_t_us_ <= t_us;
}

void App::on_events(const protocol::AssemblerEvents& events, bool old_publishable,
                    bool new_publishable) {
  for (std::uint8_t i = 0; i < events.count; ++i) {
    const protocol::AssemblerEvent& ev = events.events[i];
    if (ev.kind == protocol::AssemblerEvent::Kind::kScanComplete) {
      if (old_publishable) {
        on_complete(ev);
      } else {
        ++counters_.scans_ignored;
      }
      scan_publishable_ = false;
      continue;
    }
    // A refused ScanStart is the new scan's drop; anything else ends the running scan.
    const bool refused = ev.reason == protocol::DropReason::kOverCapacity ||
                         ev.reason == protocol::DropReason::kUnsupported;
    on_dropped(ev, refused ? new_publishable : old_publishable);
    if (!refused) scan_publishable_ = false;
  }
}

void App::on_complete(const protocol::AssemblerEvent& ev) {
  if (trigger_ != nullptr && cfg_.trigger_action == TriggerAction::kStart) armed_ = false;
  const std::uint64_t t0 = stopwatch_->now_us();
  if (result_pending_) ++counters_.scans_superseded;
  result_seq_ = ev.scan_seq;
  analyse();
  result_pending_ = true;
  if (trigger_ != nullptr && cfg_.trigger_action == TriggerAction::kClose) {
    show(gpio::StatusLevel::kIdle);  // analysed; published at the next edge
    return;
  }
  due_t0_us_ = t0;
  publish();
}

void App::analyse() {
  const protocol::ScanView scan = assembler_.scan();
  const std::uint64_t t0 = stopwatch_->now_us();
  analyse_status_ = forward_.analyse(scan.cloud(), cfg_.forward, result_);
  const std::uint64_t t1 = stopwatch_->now_us();
  counters_.last_processing_us = clamp_u32(t1 - t0);
  counters_.max_processing_us = std::max(counters_.max_processing_us, counters_.last_processing_us);
  counters_.points_analysed += scan.count;
  if (analyse_status_ != Status::kOk && analyse_status_ != Status::kResourceExhausted) {
    ++counters_.analyse_errors;
    result_ = ForwardResult{};
  }
}

void App::fill_flags(protocol::SummaryFlags& flags) {
  const can::CanCounters& bc = bus_.counters();
  const std::uint64_t overflows = bc.rx_dropped_overflow + bc.controller_rx_overflow;
  flags.bus_errors_seen = bc.error_frames != error_frames_seen_;
  flags.rx_overflow_seen = overflows != overflows_seen_;
  error_frames_seen_ = bc.error_frames;
  overflows_seen_ = overflows;
}

void App::publish() {
  result_pending_ = false;
  ++counters_.scans_published;
  const bool analysed =
      analyse_status_ == Status::kOk || analyse_status_ == Status::kResourceExhausted;
  const Span<const PlaneStats> planes =
      analysed ? forward_.scanner().planes() : Span<const PlaneStats>();
  const ScanSummary& summary = forward_.scanner().summary();

  // As many plane rows as the queue holds now (a stalled bus must not stall the firmware).
  const std::uint32_t per_plane = cfg_.plane_details ? 3u : 1u;
  std::size_t rows = std::min<std::size_t>(planes.size(), cfg_.max_published_planes);
  const std::size_t free = tx_.free_slots();
  const std::size_t fixed = analysed ? 4u : 1u;
  if (free < fixed) {
    counters_.tx_dropped += static_cast<std::uint32_t>(fixed + rows * per_plane);
    show(gpio::StatusLevel::kFault);
    return;
  }
  rows = std::min<std::size_t>(rows, (free - fixed) / per_plane);

  protocol::Summary s;
  s.scan_seq = result_seq_;
  s.scan_status = analyse_status_;
  fill_flags(s.flags);
  s.flags.wall_found = result_.wall.found;
  s.flags.door_found = result_.door.kind != DoorKind::kNone;
  s.flags.planes_truncated = rows < planes.size() || (analysed && summary.planes_dropped > 0);
  s.flags.points_rejected = analysed && (summary.points_rejected + summary.points_over_capacity +
                                             summary.points_unscanned) > 0;
  s.plane_count = static_cast<std::uint16_t>(std::min<std::size_t>(planes.size(), 4095u));
  s.processing_time_us = cfg_.deterministic ? 0u : counters_.last_processing_us;
  if (s.flags.planes_truncated) ++counters_.planes_truncated;
  push(protocol::encode_summary(cfg_.protocol, s));
  if (analysed) {
    push(protocol::encode_wall_result(cfg_.protocol, result_.wall));
    push(protocol::encode_door_result(cfg_.protocol, result_.door, protocol::DoorPage::kSize));
    push(protocol::encode_door_result(cfg_.protocol, result_.door, protocol::DoorPage::kPosition));
    for (std::size_t i = 0; i < rows; ++i) {
      push(protocol::encode_plane_result(cfg_.protocol, protocol::plane_row(planes[i])));
      if (cfg_.plane_details) {
        push(protocol::encode_plane_detail(cfg_.protocol, protocol::plane_detail(planes[i])));
        push(protocol::encode_plane_extent(cfg_.protocol, protocol::plane_extent(planes[i])));
      }
    }
  }
  latency_pending_ = true;
  latency_mark_ = tx_.pushed();
  latency_t0_us_ = due_t0_us_;
  ready_on_flush_ = analysed;
  if (!analysed) {
    last_dropped_ = true;
    show(gpio::StatusLevel::kFault);
  }
}

void App::on_dropped(const protocol::AssemblerEvent& ev, bool publishable) {
  protocol::Summary s;
  s.scan_seq = ev.scan_seq;
  s.scan_status = Status::kDataLoss;
  fill_flags(s.flags);
  s.flags.scan_dropped = true;
  s.drop_reason = ev.reason;
  ++counters_.scans_reported_dropped;
  push(protocol::encode_summary(cfg_.protocol, s));
  if (publishable) {
    last_dropped_ = true;
    ready_on_flush_ = false;
    show(gpio::StatusLevel::kFault);
  }
}

void App::on_edge(const gpio::GpioEdgeEvent& ev) {
  ++counters_.trigger_edges;
  if (cfg_.trigger_action == TriggerAction::kStart) {
    armed_ = true;
    armed_t_us_ = ev.t_us;
    ready_on_flush_ = false;
    show(gpio::StatusLevel::kBusy);
    return;
  }
  if (!result_pending_) {
    ++counters_.trigger_idle_edges;
    return;
  }
  due_t0_us_ = stopwatch_->now_us();
  publish();
}

void App::push(const bus::CanFrame& frame) {
  if (!tx_.push(frame)) ++counters_.tx_dropped;
}

protocol::HeartbeatCounters App::heartbeat_counters() const {
  protocol::HeartbeatCounters hb;
  assembler_.fill(hb);
  const can::CanCounters& bc = bus_.counters();
  hb.bus_errors = clamp_u32(bc.error_frames);
  hb.rx_overflow = clamp_u32(bc.rx_dropped_overflow + bc.controller_rx_overflow);
  hb.tx_dropped = counters_.tx_dropped;
  return hb;
}

protocol::NodeState App::node_state() const {
  if (!started_) return protocol::NodeState::kBoot;
  if (bus_.error_state() == can::CanErrorState::kBusOff || last_dropped_) {
    return protocol::NodeState::kFault;
  }
  return assembler_.receiving() ? protocol::NodeState::kReceiving : protocol::NodeState::kIdle;
}

void App::queue_heartbeat(protocol::NodeState state) {
  if (tx_.free_slots() < protocol::kHeartbeatPages) {
    counters_.tx_dropped += protocol::kHeartbeatPages;
    return;
  }
  ++counters_.heartbeats;
  protocol::Heartbeat hb;
  hb.state = state;
  hb.counters = heartbeat_counters();
  for (std::uint8_t page = 0; page < protocol::kHeartbeatPages; ++page) {
    hb.page = page;
    hb.alive_counter = alive_counter_++;
    const Result<bus::CanFrame> f = protocol::encode_heartbeat(cfg_.protocol, hb);
    if (f.ok()) push(*f);
  }
}

void App::run_timers() {
  const std::uint64_t now = clock_.now_us();
  const protocol::AssemblerEvents events = assembler_.poll(now);
  on_events(events, scan_publishable_, publishable_at(now));
  if (cfg_.heartbeat_period_us > 0 && now >= next_heartbeat_us_) {
    queue_heartbeat(node_state());
    next_heartbeat_us_ = now + cfg_.heartbeat_period_us;
  }
}

std::uint64_t App::next_deadline_us() const {
  std::uint64_t t = kNever;
  if (started_ && cfg_.heartbeat_period_us > 0) t = next_heartbeat_us_;
  if (assembler_.receiving()) {
    t = std::min(t, last_input_t_us_ + cfg_.scan_timeout_us + 1u);
  }
  return t;
}

void App::flush(StepReport& report) {
  while (!tx_.empty()) {
    const Status s = bus_.send(tx_.front());
    if (s == Status::kWouldBlock) {
      tx_blocked_ = true;
      ++counters_.tx_would_block;
      break;
    }
    tx_blocked_ = false;
    if (s == Status::kOk) {
      ++counters_.frames_sent;
      ++report.sent;
      if (observer_ != nullptr) observer_->on_sent(tx_.front(), clock_.now_us());
    } else {
      ++counters_.tx_dropped;  // refused or link down: counted, never retried forever
    }
    tx_.pop();
    if (latency_pending_ && tx_.popped() >= latency_mark_) {
      latency_pending_ = false;
      counters_.last_latency_us = clamp_u32(stopwatch_->now_us() - latency_t0_us_);
      counters_.max_latency_us = std::max(counters_.max_latency_us, counters_.last_latency_us);
      if (ready_on_flush_) show(gpio::StatusLevel::kReady);
      ready_on_flush_ = false;
    }
  }
  if (tx_.empty()) tx_blocked_ = false;
}

Status App::finish() {
  if (!started_) return config_status_ == Status::kOk ? Status::kOk : config_status_;
  queue_heartbeat(node_state());
  StepReport ignored;
  flush(ignored);
  return tx_.empty() ? Status::kOk : Status::kWouldBlock;
}

void App::show(gpio::StatusLevel level) {
  if (level == level_) return;
  level_ = level;
  if (status_ != nullptr && status_->set(level) != Status::kOk) ++counters_.status_errors;
}

}  // namespace levelscan::firmware
