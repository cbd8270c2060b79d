// levelscan-fw: the onboard program. One poll loop over the CAN socket, the GPIO trigger's edge
// fd and a timerfd (heartbeat, scan timeout); SIGINT/SIGTERM set a stop flag. With --replay the
// same App runs on a candump log instead of a socket. See usage_text() for the flags.
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/timerfd.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdarg>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <optional>
#include <utility>

#include "levelscan/bus/clock.hpp"
#include "levelscan/can/socketcan.hpp"
#include "levelscan/firmware/app.hpp"
#include "levelscan/firmware/cli_options.hpp"
#include "levelscan/firmware/system_clock.hpp"
#include "result_printer.hpp"

#if defined(LEVELSCAN_FW_HAVE_GPIOD)
#include "levelscan/gpio/gpiod.hpp"
#endif
#if defined(LEVELSCAN_FW_HAVE_REPLAY)
#include "levelscan/sim/candump.hpp"
#include "levelscan/sim/fault_injector.hpp"
#include "levelscan/sim/replay.hpp"
#endif

namespace {

using namespace levelscan;  // NOLINT(google-build-using-namespace): one program file

volatile std::sig_atomic_t g_stop = 0;

extern "C" void on_signal(int) { g_stop = 1; }

void install_signals() {
  struct sigaction sa;
  std::memset(&sa, 0, sizeof sa);
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;  // no SA_RESTART: poll() returns EINTR and the loop sees the flag
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

/// One line on stderr, "levelscan-fw: ..."; returns the exit code 1.
__attribute__((format(printf, 1, 2))) int fail(const char* fmt, ...) {
  std::fprintf(stderr, "levelscan-fw: ");
  va_list ap;
  va_start(ap, fmt);
  std::vfprintf(stderr, fmt, ap);
  va_end(ap);
  std::fprintf(stderr, "\n");
  return 1;
}

/// Sent frames: into the --emit log (candump -l) and the per-scan printout.
class Emitter final : public firmware::TxObserver {
 public:
  Emitter(const protocol::ProtocolConfig& cfg, bool quiet, bool recorded_time)
      : printer_(cfg, quiet ? nullptr : stdout), recorded_time_(recorded_time) {}

#if defined(LEVELSCAN_FW_HAVE_REPLAY)
  bool open(const char* path, const char* iface) {
    if (writer_.open(path) != Status::kOk) return false;
    emitting_ = true;
    (void)record_.set_interface(iface != nullptr && iface[0] != '\0' ? iface : "can0");
    return true;
  }
  Status close() { return emitting_ ? writer_.close() : Status::kOk; }
#endif
  const firmware::ResultPrinter& printer() const { return printer_; }

 private:
  void do_on_sent(const bus::CanFrame& frame, std::uint64_t t_us) override {
    printer_.on_sent(frame);
#if defined(LEVELSCAN_FW_HAVE_REPLAY)
    if (!emitting_) return;
    record_.frame = frame;
    record_.t_us = recorded_time_ ? t_us : firmware::realtime_now_us();
    (void)writer_.write(record_);  // a failed write is reported by close()
#else
    (void)t_us;
#endif
  }

  firmware::ResultPrinter printer_;
  bool recorded_time_;
#if defined(LEVELSCAN_FW_HAVE_REPLAY)
  sim::LogWriter writer_;
  sim::LogRecord record_{};
  bool emitting_ = false;
#endif
};

void print_counters(const firmware::App& app, const can::CanBus& bus) {
  const firmware::FirmwareCounters& c = app.counters();
  const protocol::AssemblerCounters& a = app.assembler_counters();
  const can::CanCounters& b = bus.counters();
  std::printf("counters: frames_in=%llu scans_completed=%u scans_dropped=%u", 
              static_cast<unsigned long long>(c.frames_received), a.scans_completed,
              a.scans_dropped);
  for (std::uint8_t r = 1; r < protocol::kDropReasonCount; ++r) {
    const std::uint32_t n = a.drops[r];
    if (n > 0) {
      std::printf(" %s=%u", protocol::to_string(static_cast<protocol::DropReason>(r)), n);
    }
  }
  std::printf(
      " published=%u ignored=%u frames_malformed=%u frames_stray=%u frames_unknown=%u "
      "error_frames=%llu bus_off=%llu rx_overflow=%llu frames_sent=%llu tx_dropped=%u "
      "heartbeats=%u max_processing_ms=%.1f max_latency_ms=%.1f\n",
      c.scans_published, c.scans_ignored, a.frames_malformed, a.frames_stray, a.frames_unknown,
      static_cast<unsigned long long>(b.error_frames), static_cast<unsigned long long>(b.bus_off),
      static_cast<unsigned long long>(b.rx_dropped_overflow) + b.controller_rx_overflow,
      static_cast<unsigned long long>(c.frames_sent), c.tx_dropped, c.heartbeats,
      static_cast<double>(c.max_processing_us) / 1000.0,
      static_cast<double>(c.max_latency_us) / 1000.0);
}

/// Issue 7's memory goal is about this figure: the whole process at its peak (program, fixed
/// buffers, replay buffers), as the kernel counts it.
void print_peak_memory() {
  rusage ru;
  std::memset(&ru, 0, sizeof ru);
  if (getrusage(RUSAGE_SELF, &ru) != 0) return;
  const double kib = static_cast<double>(ru.ru_maxrss);
  std::fprintf(stderr, "levelscan-fw: peak resident memory %ld KiB (%.2f MiB, %.2f MB)\n",
               ru.ru_maxrss, kib / 1024.0, kib * 1024.0 / 1e6);
}

/// Arms `tfd` for the absolute CLOCK_MONOTONIC time `deadline_us` (UINT64_MAX: disarm).
void arm_timer(int tfd, std::uint64_t deadline_us) {
  itimerspec its;
  std::memset(&its, 0, sizeof its);
  if (deadline_us != UINT64_MAX) {
    if (deadline_us == 0) deadline_us = 1;  // 0 would disarm
    its.it_value.tv_sec = static_cast<time_t>(deadline_us / 1'000'000u);
    its.it_value.tv_nsec = static_cast<long>((deadline_us % 1'000'000u) * 1000u);
  }
  timerfd_settime(tfd, TFD_TIMER_ABSTIME, &its, nullptr);
}

/// The poll loop for a real bus (and for a replay with recorded timing). Returns the exit code.
int run_poll_loop(firmware::App& app, can::CanBus& bus, gpio::TriggerInput* trigger,
                  const std::uint64_t* (*extra_deadline)(void*), void* ctx,
                  bool (*finished)(void*)) {
  const int tfd = timerfd_create(CLOCK_MONOTONIC, TFD_NONBLOCK | TFD_CLOEXEC);
  if (tfd < 0) return fail("timerfd_create failed: %s", std::strerror(errno));
  int rc = 0;
  while (g_stop == 0) {
    if (finished != nullptr && finished(ctx) && app.tx_pending() == 0) break;
    std::uint64_t deadline = app.next_deadline_us();
    if (extra_deadline != nullptr) {
      const std::uint64_t* d = extra_deadline(ctx);
      if (d != nullptr && *d < deadline) deadline = *d;
    }
    arm_timer(tfd, deadline);
    pollfd fds[3];
    nfds_t n = 0;
    if (bus.poll_fd() >= 0) {
      fds[n++] = pollfd{bus.poll_fd(), static_cast<short>(POLLIN | (app.wants_pollout() ? POLLOUT : 0)), 0};
    }
    if (trigger != nullptr && trigger->poll_fd() >= 0) fds[n++] = pollfd{trigger->poll_fd(), POLLIN, 0};
    fds[n++] = pollfd{tfd, POLLIN, 0};
    const int ready = poll(fds, n, -1);
    if (ready < 0) {
      if (errno == EINTR) continue;
      rc = fail("poll failed: %s", std::strerror(errno));
      break;
    }
    std::uint64_t expirations = 0;
    if ((fds[n - 1].revents & POLLIN) != 0) {
      (void)!read(tfd, &expirations, sizeof expirations);
    }
    firmware::StepReport r;
    do {
      r = app.step();
    } while (r.more_rx && g_stop == 0);
  }
  close(tfd);
  return rc;
}

}  // namespace

int main(int argc, char** argv) {
  firmware::CliOptions opt;
  char err[400];
  if (firmware::parse_cli(argc, argv, opt, err, sizeof err) != Status::kOk) {
    std::fprintf(stderr, "levelscan-fw: %s (see levelscan-fw --help)\n", err);
    return 2;
  }
  if (opt.help) {
    std::fputs(firmware::usage_text(), stdout);
    return 0;
  }
  install_signals();
  firmware::FirmwareConfig cfg = opt.config;

  firmware::MonotonicClock mono;
  bus::ManualClock recorded;  // the recording's time, for a replay as fast as possible
  const bool fast_replay = opt.replay_path != nullptr && !opt.realtime;
  const bus::Clock& clock = fast_replay ? static_cast<const bus::Clock&>(recorded) : mono;

  // The bus.
  std::optional<can::SocketCan> socket;
  can::CanBus* bus = nullptr;
  const char* iface = opt.can_iface;
#if defined(LEVELSCAN_FW_HAVE_REPLAY)
  sim::LogFrameSource log;
  std::optional<sim::FaultInjector> injector;
  std::optional<sim::ReplayCanBus> replay;
#endif
  if (opt.can_iface != nullptr) {
    can::SocketCanOptions so;
    so.enable_fd = true;
    so.require_fd = opt.fd;
    so.clock = &mono;
    so.rcvbuf_bytes = static_cast<int>(std::min<std::uint64_t>(
        std::uint64_t{opt.rx_buffer_kb} * 1024u, 0x7FFFFFFF));
    can::OpenError why;
    Result<can::SocketCan> r = can::SocketCan::open(opt.can_iface, so, &why);
    if (!r.ok()) {
      if (why.sys_errno == EAFNOSUPPORT) {
        return fail("cannot open CAN interface %s: this kernel has no SocketCAN (PF_CAN: "
                    "EAFNOSUPPORT); use --replay FILE.log, or load the can and can_raw modules",
                    opt.can_iface);
      }
      return fail("cannot open CAN interface %s: %s", opt.can_iface,
                  why.c_str()[0] != '\0' ? why.c_str() : to_string(r.status()));
    }
    socket.emplace(std::move(r.value()));
    bus = &*socket;
    cfg.protocol.fd = socket->fd_enabled();
  } else {
#if defined(LEVELSCAN_FW_HAVE_REPLAY)
    std::size_t records = 0;
    if (sim::check_log(opt.replay_path, records, err, sizeof err) != Status::kOk) {
      return fail("%s", err);
    }
    if (log.open(opt.replay_path) != Status::kOk) return fail("%s", log.error());
    sim::FrameSource* source = &log;
    if (opt.faults != nullptr) {
      sim::FaultRates rates;
      if (sim::parse_fault_spec(opt.faults, rates, err, sizeof err) != Status::kOk) {
        std::fprintf(stderr, "levelscan-fw: --faults: %s (see levelscan-fw --help)\n", err);
        return 2;
      }
      injector.emplace(log, cfg.protocol, rates, opt.fault_seed);
      source = &*injector;
    }
    if (fast_replay) {
      replay.emplace(*source, recorded);
    } else {
      replay.emplace(*source, mono, sim::Pacing::kRecorded);
    }
    if (replay->prime() == Status::kDataLoss) return fail("%s", replay->source().error());
    if (fast_replay && replay->next_recorded_us() != sim::ReplayCanBus::kNoTime) {
      recorded.set_us(replay->next_recorded_us());
    }
    bus = &*replay;
    iface = log.interface_name();
#else
    return fail("--replay: this build has no sim/replay (configure with "
                "LEVELSCAN_BUILD_HOST_TOOLS=ON)");
#endif
  }

  // GPIO.
  gpio::TriggerInput* trigger = nullptr;
  gpio::StatusOutput* status = nullptr;
#if defined(LEVELSCAN_FW_HAVE_GPIOD)
  std::optional<gpio::GpiodTriggerInput> gpio_trigger;
  std::optional<gpio::GpiodStatusOutput> gpio_status;
  if (opt.trigger_line != nullptr) {
    gpio::GpiodTriggerOptions to;
    to.chip_label = opt.gpio_chip;
    to.line_name = opt.trigger_line;
    to.config.edges = opt.trigger_edge;
    to.config.active_low = opt.active_low;
    to.clock = &clock;
    gpio::OpenError why;
    Result<gpio::GpiodTriggerInput> r = gpio::GpiodTriggerInput::open(to, &why);
    if (!r.ok()) {
      return fail("cannot open the trigger line: %s",
                  why.c_str()[0] != '\0' ? why.c_str() : to_string(r.status()));
    }
    gpio_trigger.emplace(std::move(r.value()));
    trigger = &*gpio_trigger;
  }
  if (opt.status_line != nullptr) {
    gpio::GpiodStatusOptions so;
    so.chip_label = opt.gpio_chip;
    so.busy_line = opt.status_line;
    so.ready_line = opt.ready_line;
    so.active_low = opt.active_low;
    gpio::OpenError why;
    Result<gpio::GpiodStatusOutput> r = gpio::GpiodStatusOutput::open(so, &why);
    if (!r.ok()) {
      return fail("cannot open the status line(s): %s",
                  why.c_str()[0] != '\0' ? why.c_str() : to_string(r.status()));
    }
    gpio_status.emplace(std::move(r.value()));
    status = &*gpio_status;
  }
#else
  if (opt.gpio_chip != nullptr) return fail("--gpio-chip: this build has no libgpiod backend");
#endif

  firmware::App app(cfg, *bus, clock, trigger, status);
  if (app.config_status() != Status::kOk) {
    std::fprintf(stderr, "levelscan-fw: the configuration was refused (%s)\n",
                 to_string(app.config_status()));
    return 2;
  }
  app.set_stopwatch(&mono);
  Emitter emitter(cfg.protocol, opt.quiet, fast_replay);
#if defined(LEVELSCAN_FW_HAVE_REPLAY)
  if (opt.emit_path != nullptr && !emitter.open(opt.emit_path, iface)) {
    return fail("--emit %s: cannot create the file: %s", opt.emit_path, std::strerror(errno));
  }
#else
  if (opt.emit_path != nullptr) return fail("--emit: this build has no candump writer");
  (void)iface;
#endif
  app.set_observer(&emitter);
  if (const Status s = app.start(); s != Status::kOk) {
    return fail("cannot start: setting the CAN filters failed (%s)", to_string(s));
  }
  const firmware::App::WorkspaceBytes ws = app.workspace();
  const auto mib = [](std::size_t bytes) { return static_cast<double>(bytes) / (1024.0 * 1024.0); };
  std::fprintf(stderr,
               "levelscan-fw: node %u, ids 0x%03X.., %s, workspace %.2f MiB (scan buffer %.2f, "
               "forward view %.2f, tx queue %.2f) for %u points\n",
               static_cast<unsigned>(cfg.protocol.node_id),
               static_cast<unsigned>(protocol::message_id(cfg.protocol,
                                                          protocol::MessageKind::kScanStart)),
               opt.can_iface != nullptr ? opt.can_iface : opt.replay_path, mib(ws.total()),
               mib(ws.scan_buffer), mib(ws.forward_view), mib(ws.tx_queue),
               static_cast<unsigned>(cfg.capacities.max_points));

  int rc = 0;
  if (opt.can_iface != nullptr) {
    rc = run_poll_loop(app, *bus, trigger, nullptr, nullptr, nullptr);
  } else {
#if defined(LEVELSCAN_FW_HAVE_REPLAY)
    sim::ReplayCanBus& rb = *replay;
    if (fast_replay) {
      while (g_stop == 0 && !rb.finished()) {
        (void)app.step();
        // Trigger edges (a real line with a replay) need a look at their fd now and then.
      }
    } else {
      static std::uint64_t due = 0;
      const auto next = [](void* p) -> const std::uint64_t* {
        due = static_cast<sim::ReplayCanBus*>(p)->next_due_us();
        return &due;
      };
      const auto done = [](void* p) { return static_cast<sim::ReplayCanBus*>(p)->finished(); };
      rc = run_poll_loop(app, *bus, trigger, next, &rb, done);
    }
    if (rb.source_status() != Status::kOk) {
      rc = fail("%s", rb.source().error());
    } else if (g_stop == 0) {
      // The recording ended: a scan still open times out as it would on a quiet bus.
      if (fast_replay) {
        recorded.advance_us(cfg.scan_timeout_us + 1u);
      } else {
        usleep(static_cast<useconds_t>(cfg.scan_timeout_us + 1000u));
      }
      (void)app.step();
    }
    if (injector) {
      const sim::FaultCounters& f = injector->counters();
      std::printf(
          "faults: seed=%llu frames_in=%llu frames_out=%llu dropped=%llu duplicated=%llu "
          "reordered=%llu corrupted=%llu error_frames=%llu bus_offs=%llu lost_bus_off=%llu "
          "scans=%llu scans_cut=%llu scans_damaged=%llu\n",
          static_cast<unsigned long long>(opt.fault_seed),
          static_cast<unsigned long long>(f.frames_in), static_cast<unsigned long long>(f.frames_out),
          static_cast<unsigned long long>(f.dropped), static_cast<unsigned long long>(f.duplicated),
          static_cast<unsigned long long>(f.reordered), static_cast<unsigned long long>(f.corrupted),
          static_cast<unsigned long long>(f.error_frames),
          static_cast<unsigned long long>(f.bus_offs),
          static_cast<unsigned long long>(f.frames_lost_bus_off),
          static_cast<unsigned long long>(f.scans), static_cast<unsigned long long>(f.scans_cut),
          static_cast<unsigned long long>(f.scans_damaged));
    }
#endif
  }
  for (int tries = 0; app.finish() == Status::kWouldBlock && tries < 100; ++tries) {
    usleep(10'000);  // the last heartbeat waits for room in the TX queue, briefly
  }
  print_counters(app, *bus);
  if (emitter.printer().decode_failures() > 0) {
    std::fprintf(stderr, "levelscan-fw: %u sent frames did not decode\n",
                 emitter.printer().decode_failures());
    rc = 1;
  }
#if defined(LEVELSCAN_FW_HAVE_REPLAY)
  if (emitter.close() != Status::kOk) rc = fail("--emit %s: writing failed", opt.emit_path);
#endif
  std::fflush(stdout);
  print_peak_memory();
  return rc;
}
