#include "levelscan/sim/replay.hpp"

#include <cstdio>
#include <cstring>

namespace levelscan::sim {

Status SpanFrameSource::do_next(can::TimedCanFrame& out) {
  if (next_ >= frames_.size()) return Status::kOutOfRange;
  out = frames_[next_++];
  return Status::kOk;
}

Status LogFrameSource::open(const char* path) {
  failed_ = false;
  interface_[0] = '\0';
  error_[0] = '\0';
  if (reader_.open(path) != Status::kOk) {
    std::snprintf(error_.data(), error_.size(), "%s: cannot open", path);
    failed_ = true;
    return Status::kNotFound;
  }
  return Status::kOk;
}

Status LogFrameSource::do_next(can::TimedCanFrame& out) {
  if (failed_) return Status::kDataLoss;
  LogRecord rec;
  const Status s = reader_.next(rec);
  if (s == Status::kOutOfRange) return s;
  if (s != Status::kOk) {
    failed_ = true;
    std::snprintf(error_.data(), error_.size(), "%s",
                  s == Status::kDataLoss ? reader_.error() : "log not open");
    return Status::kDataLoss;
  }
  if (interface_[0] == '\0') {
    std::snprintf(interface_.data(), interface_.size(), "%s", rec.interface.data());
  }
  out.frame = rec.frame;
  out.t_us = rec.t_us;
  return Status::kOk;
}

Status check_log(const char* path, std::size_t& records, char* error, std::size_t cap) {
  records = 0;
  if (cap > 0) error[0] = '\0';
  LogReader reader;
  if (reader.open(path) != Status::kOk) {
    std::snprintf(error, cap, "%s: cannot open", path);
    return Status::kNotFound;
  }
  LogRecord rec;
  for (;;) {
    const Status s = reader.next(rec);
    if (s == Status::kOutOfRange) return Status::kOk;
    if (s != Status::kOk) {
      std::snprintf(error, cap, "%s", reader.error());
      return Status::kDataLoss;
    }
    ++records;
  }
}

ReplayCanBus::ReplayCanBus(FrameSource& source, bus::ManualClock& clock)
    : source_(source), clock_(clock), manual_(&clock), pacing_(Pacing::kAsFastAsPossible) {}

ReplayCanBus::ReplayCanBus(FrameSource& source, const bus::Clock& clock, Pacing pacing)
    : source_(source), clock_(clock), pacing_(pacing) {}

void ReplayCanBus::load() {
  while (!has_pending_ && !done_) {
    const Status s = source_.next(pending_);
    if (s == Status::kOk) {
      has_pending_ = true;
      return;
    }
    done_ = true;
    if (s != Status::kOutOfRange) source_status_ = s;
  }
}

Status ReplayCanBus::prime() {
  load();
  if (has_pending_) return Status::kOk;
  return source_status_ != Status::kOk ? source_status_ : Status::kOutOfRange;
}

std::uint64_t ReplayCanBus::next_due_us() const {
  if (!has_pending_) return kNoTime;
  if (pacing_ == Pacing::kAsFastAsPossible || !have_offset_) return clock_.now_us();
  const std::int64_t due = static_cast<std::int64_t>(pending_.t_us) + offset_us_;
  return due < 0 ? 0 : static_cast<std::uint64_t>(due);
}

Status ReplayCanBus::do_receive(bus::CanFrame& out, std::uint64_t& t_us) {
  for (;;) {
    load();
    if (!has_pending_) return Status::kWouldBlock;
    if (pacing_ == Pacing::kAsFastAsPossible) {
      if (manual_ != nullptr && pending_.t_us > manual_->now_us()) manual_->set_us(pending_.t_us);
      t_us = clock_.now_us();
    } else {
      const std::uint64_t now = clock_.now_us();
      if (!have_offset_) {
        offset_us_ = static_cast<std::int64_t>(now) - static_cast<std::int64_t>(pending_.t_us);
        have_offset_ = true;
      }
      if (now < next_due_us()) return Status::kWouldBlock;
      t_us = now;
    }
    has_pending_ = false;
    if (!accept_all_ && !can::filters_accept(Span<const can::CanFilter>(filters_.data(),
                                                                        filter_count_),
                                             pending_.frame)) {
      ++filtered_;
      continue;
    }
    out = pending_.frame;
    ++delivered_;
    return Status::kOk;
  }
}

Status ReplayCanBus::do_send(const bus::CanFrame&) { return Status::kOk; }

Status ReplayCanBus::do_set_filters(Span<const can::CanFilter> filters) {
  filter_count_ = filters.size();
  for (std::size_t i = 0; i < filter_count_; ++i) filters_[i] = filters[i];
  accept_all_ = false;
  return Status::kOk;
}

}  // namespace levelscan::sim
