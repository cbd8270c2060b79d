#include "levelscan/can/can_error.hpp"

namespace levelscan::can {
namespace {

std::uint8_t byte_or_zero(const bus::CanFrame& frame, std::uint8_t index) {
  return index < frame.len && index < bus::kClassicMaxLen ? frame.data[index] : std::uint8_t{0};
}

}  // namespace

ErrorFrameInfo decode_error_frame(const bus::CanFrame& frame) {
  ErrorFrameInfo info;
  if (!frame.error) return info;
  info.classes = frame.id & err::kAllClasses;
  if ((info.classes & err::kCrtl) != 0) info.controller = byte_or_zero(frame, 1);
  if ((info.classes & err::kProt) != 0) {
    info.protocol_type = byte_or_zero(frame, 2);
    info.protocol_location = byte_or_zero(frame, 3);
  }
  if ((info.classes & err::kTrx) != 0) info.transceiver = byte_or_zero(frame, 4);
  if ((info.classes & err::kCnt) != 0) {
    info.has_counters = true;
    info.tx_error_count = byte_or_zero(frame, 6);
    info.rx_error_count = byte_or_zero(frame, 7);
  }
  return info;
}

bus::CanFrame make_error_frame(std::uint32_t classes, std::uint8_t controller,
                               std::uint8_t tx_error_count, std::uint8_t rx_error_count) {
  bus::CanFrame frame;
  frame.error = true;
  frame.id = classes & err::kAllClasses;
  frame.len = bus::kClassicMaxLen;
  frame.data[1] = controller;
  frame.data[6] = tx_error_count;
  frame.data[7] = rx_error_count;
  return frame;
}

CanErrorState next_error_state(CanErrorState previous, const ErrorFrameInfo& info) {
  if ((info.classes & err::kBusOff) != 0) return CanErrorState::kBusOff;
  if ((info.classes & err::kRestarted) != 0) return CanErrorState::kErrorActive;
  if ((info.classes & err::kCrtl) != 0) {
    const std::uint8_t c = info.controller;
    if ((c & (err::kCrtlRxPassive | err::kCrtlTxPassive)) != 0) return CanErrorState::kErrorPassive;
    if ((c & (err::kCrtlRxWarning | err::kCrtlTxWarning)) != 0) return CanErrorState::kErrorWarning;
    if ((c & err::kCrtlActive) != 0) return CanErrorState::kErrorActive;
  }
  return previous;
}

}  // namespace levelscan::can
