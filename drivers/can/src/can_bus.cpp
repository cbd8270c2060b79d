#include "levelscan/can/can_bus.hpp"

#include <algorithm>

namespace levelscan::can {

bool filter_accepts(const CanFilter& filter, const bus::CanFrame& frame) {
  if (frame.error) return true;
  if (frame.extended != filter.extended) return false;
  return (frame.id & filter.mask) == (filter.id & filter.mask);
}

bool filters_accept(Span<const CanFilter> filters, const bus::CanFrame& frame) {
  if (frame.error) return true;
  return std::any_of(filters.begin(), filters.end(),
                     [&frame](const CanFilter& f) { return filter_accepts(f, frame); });
}

Status check_filter(const CanFilter& filter) {
  const std::uint32_t limit = filter.extended ? bus::kExtIdMask : bus::kStdIdMask;
  if ((filter.id & ~limit) != 0 || (filter.mask & ~limit) != 0) return Status::kInvalidArgument;
  return Status::kOk;
}

Status check_frame_for_send(const bus::CanFrame& frame, bool fd_enabled) {
  if (frame.error) return Status::kInvalidArgument;
  const std::uint32_t limit = frame.extended ? bus::kExtIdMask : bus::kStdIdMask;
  if ((frame.id & ~limit) != 0) return Status::kInvalidArgument;
  if (frame.fd) {
    if (!fd_enabled || frame.remote) return Status::kInvalidArgument;
    if (frame.len > bus::kFdMaxLen || !bus::is_valid_fd_len(frame.len)) {
      return Status::kInvalidArgument;
    }
    return Status::kOk;
  }
  if (frame.brs || frame.esi) return Status::kInvalidArgument;
  if (frame.len > bus::kClassicMaxLen) return Status::kInvalidArgument;
  return Status::kOk;
}

CanErrorState account_error_frame(const ErrorFrameInfo& info, CanErrorState state, CanCounters& c) {
  ++c.error_frames;
  const std::uint32_t k = info.classes;
  if ((k & err::kTxTimeout) != 0) ++c.tx_timeouts;
  if ((k & err::kLostArb) != 0) ++c.lost_arbitration;
  if ((k & err::kCrtl) != 0) {
    ++c.controller_problems;
    if ((info.controller & err::kCrtlRxOverflow) != 0) ++c.controller_rx_overflow;
    if ((info.controller & err::kCrtlTxOverflow) != 0) ++c.controller_tx_overflow;
  }
  if ((k & err::kProt) != 0) ++c.protocol_violations;
  if ((k & err::kTrx) != 0) ++c.transceiver_errors;
  if ((k & err::kAck) != 0) ++c.ack_errors;
  if ((k & err::kBusError) != 0) ++c.bus_errors;
  if ((k & err::kRestarted) != 0) ++c.restarts;
  if (info.has_counters) {
    c.tx_error_count = info.tx_error_count;
    c.rx_error_count = info.rx_error_count;
  }
  const CanErrorState next = next_error_state(state, info);
  if (next != state) {
    if (next == CanErrorState::kBusOff) ++c.bus_off;
    if (next == CanErrorState::kErrorPassive) ++c.error_passive;
    if (next == CanErrorState::kErrorWarning) ++c.error_warning;
  }
  return next;
}

Status CanBus::send(const bus::CanFrame& frame) {
  if (check_frame_for_send(frame, do_fd_enabled()) != Status::kOk) {
    ++counters_.tx_rejected;
    return Status::kInvalidArgument;
  }
  const Status s = do_send(frame);
  switch (s) {
    case Status::kOk:
      ++counters_.tx_frames;
      break;
    case Status::kWouldBlock:
      ++counters_.tx_would_block;
      break;
    default:
      ++counters_.tx_failed;
      break;
  }
  return s;
}

Status CanBus::receive(bus::CanFrame& out, std::uint64_t& t_us) {
  const Status s = do_receive(out, t_us);
  if (s == Status::kOk) {
    if (out.error) {
      error_state_ = account_error_frame(decode_error_frame(out), error_state_, counters_);
    } else {
      ++counters_.rx_frames;
    }
  } else if (s != Status::kWouldBlock && s != Status::kDataLoss) {
    ++counters_.rx_failed;
  }
  return s;
}

Status CanBus::set_filters(Span<const CanFilter> filters) {
  if (filters.size() > kMaxFilters) return Status::kResourceExhausted;
  for (const CanFilter& f : filters) {
    LEVELSCAN_TRY(check_filter(f));
  }
  return do_set_filters(filters);
}

Status CanBus::accept_all() {
  const CanFilter all[2] = {{0, 0, false}, {0, 0, true}};
  return set_filters(Span<const CanFilter>(all, 2));
}

}  // namespace levelscan::can
