#include "levelscan/firmware/frame_queue.hpp"

namespace levelscan::firmware {

bool FrameQueue::push(const bus::CanFrame& frame) {
  if (count_ == slots_.size()) return false;
  slots_[(head_ + count_) % slots_.size()] = frame;
  ++count_;
  ++pushed_;
  return true;
}

void FrameQueue::pop() {
  if (count_ == 0) return;
  head_ = (head_ + 1) % slots_.size();
  --count_;
  ++popped_;
}

}  // namespace levelscan::firmware
