#include "levelscan/protocol/scan_assembler.hpp"

#include "levelscan/protocol/codec.hpp"

namespace levelscan::protocol {

namespace {

/// The first of `events` of this kind, or nullptr.
const AssemblerEvent* first_of(const AssemblerEvents& events, AssemblerEvent::Kind kind) {
  for (std::uint8_t i = 0; i < events.count; ++i) {
    if (events.events[i].kind == kind) return &events.events[i];
  }
  return nullptr;
}

void push(AssemblerEvents& out, const AssemblerEvent& ev) {
  // At most two events can happen per call (a drop, then a refused start); keep the first two.
  if (out.count < out.events.size()) out.events[out.count++] = ev;
}

}  // namespace

const AssemblerEvent* AssemblerEvents::completed() const {
  return first_of(*this, AssemblerEvent::Kind::kScanComplete);
}

const AssemblerEvent* AssemblerEvents::dropped() const {
  return first_of(*this, AssemblerEvent::Kind::kScanDropped);
}

ScanAssembler::ScanAssembler(const ProtocolConfig& cfg, float* xyz_buffer,
                             std::uint32_t capacity_points, std::uint32_t timeout_us)
    : cfg_(cfg),
      xyz_(xyz_buffer),
      capacity_(xyz_buffer != nullptr ? capacity_points : 0),
      timeout_us_(timeout_us),
      status_(validate(cfg) == Status::kOk && xyz_buffer != nullptr && capacity_points > 0
                  ? Status::kOk
                  : Status::kInvalidArgument) {}

ScanView ScanAssembler::scan() const {
  return have_scan_ ? done_ : ScanView{};
}

AssemblerEvents ScanAssembler::poll(std::uint64_t t_us) {
  AssemblerEvents out;
  if (status_ == Status::kOk) check_timeout(t_us, out);
  return out;
}

AssemblerEvents ScanAssembler::consume(const bus::CanFrame& frame, std::uint64_t t_us) {
  AssemblerEvents out;
  ++counters_.frames_in;
  if (status_ != Status::kOk) {
    ++counters_.frames_unknown;
    return out;
  }
  check_timeout(t_us, out);
  if (frame.error) {
    ++counters_.frames_bus_error;
    return out;
  }
  const MessageKind kind = classify(cfg_, frame);
  // A malformed frame of ours mid-scan means lost data: the scan cannot be trusted.
  auto malformed = [&]() {
    ++counters_.frames_malformed;
    if (receiving_) drop(DropReason::kMalformedFrame, out);
  };
  // Points and ScanEnd frames count only inside a scan: one outside any is stray.
  auto in_scan = [&](bool decoded) {
    if (!decoded) {
      malformed();
      return false;
    }
    if (!receiving_) {
      ++counters_.frames_stray;
      return false;
    }
    return true;
  };
  switch (kind) {
    case MessageKind::kScanStart: {
      const Result<ScanStart> start = decode_scan_start(frame);
      if (!start.ok()) {
        malformed();
        break;
      }
      if (receiving_) drop(DropReason::kRestart, out);
      begin(*start, t_us, out);
      break;
    }
    case MessageKind::kPoints: {
      const Result<PointFrame> msg = decode_points(frame);
      if (in_scan(msg.ok())) {
        last_t_us_ = t_us;
        on_points(*msg, out);
      }
      break;
    }
    case MessageKind::kPointsFd: {
      const Result<PointsFdFrame> msg = decode_points_fd(frame);
      if (in_scan(msg.ok())) {
        last_t_us_ = t_us;
        on_points_fd(*msg, out);
      }
      break;
    }
    case MessageKind::kScanEnd: {
      const Result<ScanEnd> msg = decode_scan_end(frame);
      if (in_scan(msg.ok())) on_scan_end(*msg, out);
      break;
    }
    default:
      ++counters_.frames_unknown;
      break;
  }
  return out;
}

void ScanAssembler::begin(const ScanStart& start, std::uint64_t t_us, AssemblerEvents& out) {
  ++counters_.scans_started;
  have_scan_ = false;  // the buffer is about to be overwritten
  current_ = start;
  received_ = 0;
  crc_.reset();
  last_t_us_ = t_us;
  if (start.protocol_version != kProtocolVersion) {
    drop(DropReason::kUnsupported, out);
  } else if (start.point_count > capacity_) {
    drop(DropReason::kOverCapacity, out);
  } else {
    receiving_ = true;
  }
}

void ScanAssembler::drop(DropReason reason, AssemblerEvents& out) {
  ++counters_.scans_dropped;
  ++counters_.drops[static_cast<std::uint8_t>(reason)];
  AssemblerEvent ev;
  ev.kind = AssemblerEvent::Kind::kScanDropped;
  ev.reason = reason;
  ev.scan_seq = current_.scan_seq;
  ev.points_received = received_;
  push(out, ev);
  receiving_ = false;
}

void ScanAssembler::append(const PointMm& p) {
  std::uint8_t bytes[kPointBytes];
  point_bytes(p, bytes);
  crc_.update(bytes, kPointBytes);
  point_to_metres(p, xyz_ + std::size_t{3} * received_);
  ++received_;
}

void ScanAssembler::on_points(const PointFrame& msg, AssemblerEvents& out) {
  const auto expected = static_cast<std::uint16_t>(received_ & 0xFFFFu);
  if (msg.point_index != expected) {
    const auto ahead = static_cast<std::uint16_t>(msg.point_index - expected);
    drop(ahead < 0x8000u ? DropReason::kIndexGap : DropReason::kIndexRepeat, out);
    return;
  }
  if (received_ >= current_.point_count) {
    drop(DropReason::kCountMismatch, out);
    return;
  }
  append(msg.point);
}

void ScanAssembler::on_points_fd(const PointsFdFrame& msg, AssemblerEvents& out) {
  if (msg.start_index != received_) {
    drop(msg.start_index > received_ ? DropReason::kIndexGap : DropReason::kIndexRepeat, out);
    return;
  }
  if (std::uint64_t{received_} + msg.count > current_.point_count) {
    drop(DropReason::kCountMismatch, out);
    return;
  }
  for (std::uint8_t k = 0; k < msg.count; ++k) append(msg.points[k]);
}

void ScanAssembler::on_scan_end(const ScanEnd& msg, AssemblerEvents& out) {
  if (msg.scan_seq_lo != static_cast<std::uint8_t>(current_.scan_seq & 0xFFu)) {
    drop(DropReason::kSeqMismatch, out);
    return;
  }
  if (msg.point_count != current_.point_count || received_ != current_.point_count) {
    drop(DropReason::kCountMismatch, out);
    return;
  }
  if (msg.points_crc32 != crc_.value()) {
    drop(DropReason::kCrcMismatch, out);
    return;
  }
  receiving_ = false;
  ++counters_.scans_completed;
  have_scan_ = true;
  done_ = ScanView{current_.scan_seq, current_.axis_hint, current_.points_fd, xyz_, received_};
  AssemblerEvent ev;
  ev.kind = AssemblerEvent::Kind::kScanComplete;
  ev.scan_seq = current_.scan_seq;
  ev.points_received = received_;
  push(out, ev);
}

void ScanAssembler::check_timeout(std::uint64_t t_us, AssemblerEvents& out) {
  // A clock that steps back is treated as no time passing.
  if (receiving_ && t_us > last_t_us_ && t_us - last_t_us_ > timeout_us_) {
    drop(DropReason::kTimeout, out);
  }
}

void ScanAssembler::fill(HeartbeatCounters& hb) const {
  const AssemblerCounters& c = counters_;
  hb.frames_malformed = c.frames_malformed;
  hb.frames_unknown = c.frames_unknown;
  hb.frames_stray = c.frames_stray;
  hb.scans_completed = c.scans_completed;
  hb.scans_dropped = c.scans_dropped;
  hb.crc_mismatch = c.dropped(DropReason::kCrcMismatch);
  hb.drop_index_gap = c.dropped(DropReason::kIndexGap);
  hb.drop_index_repeat = c.dropped(DropReason::kIndexRepeat);
  hb.drop_restart = c.dropped(DropReason::kRestart);
  hb.drop_count_mismatch = c.dropped(DropReason::kCountMismatch);
  hb.drop_over_capacity = c.dropped(DropReason::kOverCapacity);
  hb.drop_timeout = c.dropped(DropReason::kTimeout);
  hb.drop_malformed = c.dropped(DropReason::kMalformedFrame);
  hb.drop_seq_mismatch = c.dropped(DropReason::kSeqMismatch);
  hb.drop_unsupported = c.dropped(DropReason::kUnsupported);
}

}  // namespace levelscan::protocol
