#include "levelscan/gpio/fake_gpio.hpp"

namespace levelscan::gpio {

FakeTriggerInput::FakeTriggerInput(const bus::Clock& clock, TriggerConfig config)
    : clock_(clock), config_(config) {}

void FakeTriggerInput::set_physical_level(bool high) {
  if (high == high_) return;
  high_ = high;
  const Edge edge = logical_edge(high ? Edge::kRising : Edge::kFalling, config_.active_low);
  if (!edge_selected(config_.edges, edge)) return;
  if (count_ == kEventCapacity) {
    ++mutable_counters().dropped;
    return;
  }
  events_[(head_ + count_) % kEventCapacity] = GpioEdgeEvent{edge, clock_.now_us()};
  ++count_;
}

Status FakeTriggerInput::do_read_event(GpioEdgeEvent& out) {
  if (failing_) return Status::kUnavailable;
  if (count_ == 0) return Status::kWouldBlock;
  out = events_[head_];
  head_ = (head_ + 1) % kEventCapacity;
  --count_;
  return Status::kOk;
}

Status FakeTriggerInput::do_read_level(bool& active) {
  if (failing_) return Status::kUnavailable;
  active = high_ != config_.active_low;
  return Status::kOk;
}

Status FakeStatusOutput::do_write(StatusLevel level, StatusLines lines) {
  if (failing_) return Status::kUnavailable;
  lines_ = lines;
  const Record r{level, lines, clock_.now_us()};
  if (count_ == kHistoryCapacity) {
    history_[head_] = r;
    head_ = (head_ + 1) % kHistoryCapacity;
    ++overwritten_;
  } else {
    history_[(head_ + count_) % kHistoryCapacity] = r;
    ++count_;
  }
  return Status::kOk;
}

}  // namespace levelscan::gpio
