#pragma once
/// The firmware's transmit queue: a ring of frames with a capacity fixed at construction, so
/// result bursts survive a full CAN TX queue (kWouldBlock) and go out after POLLOUT.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "levelscan/bus/can_frame.hpp"

namespace levelscan::firmware {

class FrameQueue {
 public:
  /// Allocates room for `capacity` frames (once, here).
  explicit FrameQueue(std::size_t capacity) : slots_(capacity > 0 ? capacity : 1) {}

  /// Appends a frame; false (nothing changes) when full.
  bool push(const bus::CanFrame& frame);
  /// The oldest frame; only when !empty().
  const bus::CanFrame& front() const { return slots_[head_]; }
  /// Removes the oldest frame (no-op when empty).
  void pop();

  bool empty() const { return count_ == 0; }
  std::size_t size() const { return count_; }
  std::size_t capacity() const { return slots_.size(); }
  std::size_t free_slots() const { return slots_.size() - count_; }
  /// Frames ever pushed / popped (monotonic): marks for "this scan's last frame has gone out".
  std::uint64_t pushed() const { return pushed_; }
  std::uint64_t popped() const { return popped_; }

 private:
  std::vector<bus::CanFrame> slots_;
  std::size_t head_ = 0;
  std::size_t count_ = 0;
  std::uint64_t pushed_ = 0;
  std::uint64_t popped_ = 0;
};

}  // namespace levelscan::firmware
