#include "levelscan/can/fake_can_bus.hpp"

namespace levelscan::can {

FakeCanBus::FakeCanBus(const bus::Clock& clock, bool fd_enabled, Span<RxSlot> rx,
                       Span<TimedCanFrame> tx)
    : clock_(clock), fd_enabled_(fd_enabled), rx_(rx), tx_(tx) {
  // The state after open accepts every data frame, like a fresh SocketCAN socket.
  filters_[0] = CanFilter{0, 0, false};
  filters_[1] = CanFilter{0, 0, true};
  filter_count_ = 2;
}

Status FakeCanBus::push_rx(const RxSlot& slot) {
  if (rx_count_ == rx_.size()) {
    ++mutable_counters().rx_dropped_overflow;
    last_error_ = "fake RX queue full: frame dropped";
    return Status::kResourceExhausted;
  }
  rx_[(rx_head_ + rx_count_) % rx_.size()] = slot;
  ++rx_count_;
  return Status::kOk;
}

Status FakeCanBus::inject(const bus::CanFrame& frame) {
  if (!link_up_) return Status::kUnavailable;
  if (!frame.error && check_frame_for_send(frame, fd_enabled_) != Status::kOk) {
    return Status::kInvalidArgument;
  }
  if (frame.error && frame.len > bus::kClassicMaxLen) return Status::kInvalidArgument;
  if (!filters_accept(filters(), frame)) {
    ++rx_filtered_;
    return Status::kOk;
  }
  RxSlot slot;
  slot.timed.frame = frame;
  slot.timed.t_us = clock_.now_us();
  return push_rx(slot);
}

Status FakeCanBus::inject_bad_read() {
  if (!link_up_) return Status::kUnavailable;
  RxSlot slot;
  slot.bad_read = true;
  slot.timed.t_us = clock_.now_us();
  return push_rx(slot);
}

void FakeCanBus::set_link_up(bool up) {
  if (link_up_ && !up) net_down_pending_ = true;
  if (up) net_down_pending_ = false;
  link_up_ = up;
}

Status FakeCanBus::pop_tx(TimedCanFrame& out) {
  if (tx_count_ == 0) return Status::kWouldBlock;
  out = tx_[tx_head_];
  tx_head_ = (tx_head_ + 1) % tx_.size();
  --tx_count_;
  return Status::kOk;
}

Status FakeCanBus::do_send(const bus::CanFrame& frame) {
  if (!link_up_) {
    ++mutable_counters().net_down;
    last_error_ = "fake link down (ENETDOWN)";
    return Status::kUnavailable;
  }
  if (tx_space_ == 0 || tx_count_ == tx_.size()) return Status::kWouldBlock;
  if (tx_space_ != kUnlimited) --tx_space_;
  tx_[(tx_head_ + tx_count_) % tx_.size()] = TimedCanFrame{frame, clock_.now_us()};
  ++tx_count_;
  return Status::kOk;
}

Status FakeCanBus::do_receive(bus::CanFrame& out, std::uint64_t& t_us) {
  if (net_down_pending_) {
    net_down_pending_ = false;
    ++mutable_counters().net_down;
    last_error_ = "fake link down (ENETDOWN)";
    return Status::kUnavailable;
  }
  if (rx_count_ == 0) return Status::kWouldBlock;
  const RxSlot slot = rx_[rx_head_];
  rx_head_ = (rx_head_ + 1) % rx_.size();
  --rx_count_;
  if (slot.bad_read) {
    ++mutable_counters().rx_bad_size;
    last_error_ = "fake bad read size";
    return Status::kDataLoss;
  }
  out = slot.timed.frame;
  t_us = slot.timed.t_us;
  return Status::kOk;
}

Status FakeCanBus::do_set_filters(Span<const CanFilter> filters) {
  filter_count_ = 0;
  for (const CanFilter& f : filters) filters_[filter_count_++] = f;
  return Status::kOk;
}

}  // namespace levelscan::can
