#include "levelscan/gpio/gpio.hpp"

namespace levelscan::gpio {

Status TriggerInput::read_event(GpioEdgeEvent& out) {
  const Status s = do_read_event(out);
  if (s == Status::kOk) {
    ++counters_.events;
    if (out.edge == Edge::kRising) {
      ++counters_.rising;
    } else {
      ++counters_.falling;
    }
  } else if (s != Status::kWouldBlock) {
    ++counters_.read_errors;
  }
  return s;
}

Status TriggerInput::read_level(bool& active) {
  const Status s = do_read_level(active);
  if (s != Status::kOk) ++counters_.read_errors;
  return s;
}

Status StatusOutput::set(StatusLevel level) {
  if (static_cast<std::uint8_t>(level) > static_cast<std::uint8_t>(StatusLevel::kFault)) {
    ++counters_.failures;
    return Status::kInvalidArgument;
  }
  const Status s = do_write(level, status_lines(level, do_has_ready_line()));
  if (s != Status::kOk) {
    ++counters_.failures;
    return s;
  }
  ++counters_.writes;
  if (level != level_) ++counters_.changes;
  level_ = level;
  return Status::kOk;
}

}  // namespace levelscan::gpio
