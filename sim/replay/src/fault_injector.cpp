#include "levelscan/sim/fault_injector.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "levelscan/can/can_error.hpp"
#include "levelscan/protocol/codec.hpp"

namespace levelscan::sim {
namespace {

Status bad_spec(char* error, std::size_t cap, const char* what, std::string_view item) {
  if (cap > 0) {
    std::snprintf(error, cap, "fault spec: %s in '%.*s'", what, static_cast<int>(item.size()),
                  item.data());
  }
  return Status::kInvalidArgument;
}

}  // namespace

Status parse_fault_spec(std::string_view spec, FaultRates& out, char* error, std::size_t cap) {
  if (cap > 0) error[0] = '\0';
  FaultRates r;
  std::size_t pos = 0;
  while (pos <= spec.size()) {
    std::size_t comma = spec.find(',', pos);
    if (comma == std::string_view::npos) comma = spec.size();
    const std::string_view item = spec.substr(pos, comma - pos);
    pos = comma + 1;
    if (item.empty()) {
      if (spec.empty()) break;
      return bad_spec(error, cap, "empty item", spec);
    }
    const std::size_t eq = item.find('=');
    if (eq == std::string_view::npos) return bad_spec(error, cap, "missing '='", item);
    const std::string_view name = item.substr(0, eq);
    const std::string_view value = item.substr(eq + 1);
    char buf[64];
    if (value.empty() || value.size() >= sizeof buf) return bad_spec(error, cap, "bad rate", item);
    std::memcpy(buf, value.data(), value.size());
    buf[value.size()] = '\0';
    errno = 0;
    char* end = nullptr;
    const double v = std::strtod(buf, &end);
    if (errno != 0 || end != buf + value.size() || !std::isfinite(v)) {
      return bad_spec(error, cap, "not a number", item);
    }
    if (v < 0.0 || v > 1.0) return bad_spec(error, cap, "rate outside [0, 1]", item);
    if (name == "drop") {
      r.drop = v;
    } else if (name == "dup") {
      r.dup = v;
    } else if (name == "reorder") {
      r.reorder = v;
    } else if (name == "corrupt") {
      r.corrupt = v;
    } else if (name == "error") {
      r.error = v;
    } else if (name == "busoff") {
      r.busoff = v;
    } else if (name == "cut") {
      r.cut = v;
    } else {
      return bad_spec(error, cap,
                      "unknown fault (drop, dup, reorder, corrupt, error, busoff, cut)", item);
    }
  }
  out = r;
  return Status::kOk;
}

FaultInjector::FaultInjector(FrameSource& inner, const protocol::ProtocolConfig& cfg,
                             const FaultRates& rates, std::uint64_t seed)
    : inner_(inner), cfg_(cfg), rates_(rates), rng_(seed ^ 0x9E3779B97F4A7C15ull) {}

std::uint64_t FaultInjector::next_u64() {  // splitmix64: the same sequence on every platform
  std::uint64_t z = (rng_ += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

double FaultInjector::uniform() { return static_cast<double>(next_u64() >> 11) * 0x1.0p-53; }

bool FaultInjector::is_scan_frame(const bus::CanFrame& f) const {
  const protocol::MessageKind k = protocol::classify(cfg_, f);
  return k == protocol::MessageKind::kScanStart || k == protocol::MessageKind::kScanEnd ||
         k == protocol::MessageKind::kPoints || k == protocol::MessageKind::kPointsFd;
}

void FaultInjector::mark(std::uint32_t bits) {
  if (!in_scan_ || scan_ordinal_ >= recorded_) return;
  ScanFaults& s = scans_[scan_ordinal_];
  const bool was_damaged = (s.faults & fault::kDamaging) != 0;
  s.faults |= bits;
  if (!was_damaged && (s.faults & fault::kDamaging) != 0) ++counters_.scans_damaged;
}

void FaultInjector::begin_scan(const can::TimedCanFrame& in) {
  const Result<protocol::ScanStart> start = protocol::decode_scan_start(in.frame);
  const double u_cut = uniform();
  in_scan_ = true;
  scan_ordinal_ = static_cast<std::uint32_t>(counters_.scans);
  ++counters_.scans;
  if (recorded_ < kMaxRecordedScans) {
    scans_[recorded_] = ScanFaults{scan_ordinal_, start.ok() ? start->scan_seq : std::uint16_t{0},
                                   0};
    ++recorded_;
  } else {
    ++counters_.scans_unrecorded;
  }
  cutting_ = false;
  if (start.ok() && u_cut < rates_.cut) {
    const std::uint32_t n = start->point_count;
    const std::uint32_t frames =
        start->points_fd ? (n + protocol::kPointsPerFdFrame - 1) / protocol::kPointsPerFdFrame : n;
    cutting_ = true;
    cut_after_ = static_cast<std::uint32_t>(next_u64() % (std::uint64_t{frames} + 1u));
    ++counters_.scans_cut;
    mark(fault::kCut);
  }
}

void FaultInjector::emit(const can::TimedCanFrame& f) {
  can::TimedCanFrame o = f;
  if (o.t_us < last_out_us_) o.t_us = last_out_us_;
  last_out_us_ = o.t_us;
  out_[(out_head_ + out_count_) % out_.size()] = o;
  ++out_count_;
  ++counters_.frames_out;
}

void FaultInjector::emit_error(std::uint32_t classes, std::uint8_t controller, std::uint64_t t_us) {
  can::TimedCanFrame e;
  e.frame = can::make_error_frame(classes, controller);
  e.t_us = t_us;
  ++counters_.error_frames;
  emit(e);
}

void FaultInjector::process(const can::TimedCanFrame& in) {
  ++counters_.frames_in;
  const protocol::MessageKind kind = protocol::classify(cfg_, in.frame);
  const bool scan_frame = is_scan_frame(in.frame);
  if (kind == protocol::MessageKind::kScanStart) begin_scan(in);
  const bool ends_scan = kind == protocol::MessageKind::kScanEnd;
  const auto finish_frame = [&]() {
    if (ends_scan) in_scan_ = false;
  };

  // Draw every per-frame decision up front, so one fault never shifts the others' draws.
  const double u_busoff = uniform(), u_error = uniform(), u_drop = uniform();
  const double u_corrupt = uniform(), u_dup = uniform(), u_reorder = uniform();
  const std::uint64_t extra = next_u64();

  if (cutting_ && scan_frame && kind != protocol::MessageKind::kScanStart) {
    const bool point = kind == protocol::MessageKind::kPoints ||
                       kind == protocol::MessageKind::kPointsFd;
    if (point && cut_after_ > 0) {
      --cut_after_;
    } else {
      ++counters_.frames_cut;
      if (ends_scan) cutting_ = false;
      finish_frame();
      return;
    }
  }

  if (lost_left_ > 0) {  // still off the bus
    --lost_left_;
    ++counters_.frames_lost_bus_off;
    if (scan_frame) mark(fault::kBusOffLoss);
    finish_frame();
    return;
  }
  if (restart_due_) {
    emit_error(can::err::kRestarted, 0, in.t_us);
    restart_due_ = false;
  }
  if (u_busoff < rates_.busoff) {
    ++counters_.bus_offs;
    emit_error(can::err::kBusOff, 0, in.t_us);
    lost_left_ = static_cast<std::uint32_t>(extra % 32u);
    restart_due_ = true;
    ++counters_.frames_lost_bus_off;  // this frame is the first one lost
    if (scan_frame) mark(fault::kBusOffLoss);
    finish_frame();
    return;
  }
  if (u_error < rates_.error) {
    static constexpr std::uint32_t kClasses[] = {can::err::kCrtl, can::err::kProt, can::err::kAck,
                                                 can::err::kTrx, can::err::kLostArb};
    const std::uint32_t cls = kClasses[(extra >> 8) % 5u];
    emit_error(cls, cls == can::err::kCrtl ? can::err::kCrtlRxWarning : std::uint8_t{0}, in.t_us);
    mark(fault::kErrorFrame);
  }
  if (u_drop < rates_.drop) {
    ++counters_.dropped;
    if (scan_frame) mark(fault::kDropped);
    finish_frame();
    return;
  }
  can::TimedCanFrame f = in;
  if (u_corrupt < rates_.corrupt && f.frame.len > 0 && !f.frame.error) {
    const bus::CanFrame original = f.frame;
    const std::uint32_t bits = f.frame.len * 8u;
    std::uint64_t r = extra >> 16;
    const std::uint32_t flips = 1u + static_cast<std::uint32_t>(r % 3u);
    for (std::uint32_t i = 0; i < flips; ++i) {
      r = next_u64();
      const auto bit = static_cast<std::uint32_t>(r % bits);
      f.frame.data[bit / 8u] = static_cast<std::uint8_t>(f.frame.data[bit / 8u] ^ (1u << (bit % 8u)));
    }
    if (std::memcmp(original.data.data(), f.frame.data.data(), f.frame.len) == 0) {
      f.frame.data[0] = static_cast<std::uint8_t>(f.frame.data[0] ^ 1u);  // flips cancelled out
    }
    ++counters_.corrupted;
    if (scan_frame) mark(fault::kCorrupted);
  }
  if (!held_ && u_reorder < rates_.reorder) {
    held_ = true;
    held_frame_ = f;
    ++counters_.reordered;
    if (scan_frame) mark(fault::kReordered);
    finish_frame();
    return;
  }
  emit(f);
  if (u_dup < rates_.dup) {
    emit(f);
    ++counters_.duplicated;
    if (scan_frame) mark(fault::kDuplicated);
  }
  if (held_) {  // the held frame goes out after this one
    emit(held_frame_);
    held_ = false;
    if (scan_frame) mark(fault::kReordered);
  }
  finish_frame();
}

Status FaultInjector::do_next(can::TimedCanFrame& out) {
  while (out_count_ == 0) {
    if (ended_) {
      if (!held_) return Status::kOutOfRange;
      emit(held_frame_);
      held_ = false;
      break;
    }
    can::TimedCanFrame in;
    const Status s = inner_.next(in);
    if (s == Status::kOutOfRange) {
      ended_ = true;
      continue;
    }
    if (s != Status::kOk) return s;
    process(in);
  }
  out = out_[out_head_];
  out_head_ = (out_head_ + 1) % out_.size();
  --out_count_;
  return Status::kOk;
}

}  // namespace levelscan::sim
