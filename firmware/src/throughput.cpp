#include "levelscan/firmware/throughput.hpp"

namespace levelscan::firmware {

FeedReport feed_frames(App& app, Span<const can::TimedCanFrame> frames) {
  const FirmwareCounters c0 = app.counters();
  const protocol::AssemblerCounters a0 = app.assembler_counters();
  const std::uint32_t batch = app.config().rx_batch;
  std::uint32_t in_batch = 0;
  for (const can::TimedCanFrame& f : frames) {
    app.handle_frame(f.frame, f.t_us);
    if (++in_batch == batch) {
      in_batch = 0;
      (void)app.step();
    }
  }
  (void)app.step();
  const FirmwareCounters& c1 = app.counters();
  const protocol::AssemblerCounters& a1 = app.assembler_counters();
  FeedReport r;
  r.frames = c1.frames_received - c0.frames_received;
  r.points_analysed = c1.points_analysed - c0.points_analysed;
  r.scans_completed = a1.scans_completed - a0.scans_completed;
  r.scans_dropped = a1.scans_dropped - a0.scans_dropped;
  r.scans_published = c1.scans_published - c0.scans_published;
  r.frames_sent = c1.frames_sent - c0.frames_sent;
  return r;
}

}  // namespace levelscan::firmware
