// Bytes -> what a CAN_RAW socket read could return: decode_kernel_frame() on any byte count and
// content, and parse_rx_control() on any control buffer (cmsg lengths that lie included). The
// control bytes sit in a buffer of exactly their size, so a read past it is an ASan finding.
#include <fuzzer/FuzzedDataProvider.h>

#include <cstdint>
#include <cstring>
#include <vector>

#include "../fuzz_check.hpp"
#include "levelscan/can/socketcan_codec.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace levelscan::can::socketcan;
  FuzzedDataProvider in(data, size);
  const bool truncated = in.ConsumeIntegral<std::uint8_t>() < 16;
  const auto nbytes = in.ConsumeIntegralInRange<std::size_t>(0, 80);
  std::vector<std::uint8_t> frame = in.ConsumeBytes<std::uint8_t>(nbytes);
  levelscan::bus::CanFrame out;
  out.id = 0xDEAD;
  const RxVerdict v = decode_kernel_frame(frame.empty() ? nullptr : frame.data(), frame.size(),
                                          truncated, out);
  FUZZ_CHECK(v == RxVerdict::kFrame || v == RxVerdict::kBadSize || v == RxVerdict::kMalformed,
             "known verdict");
  if (v == RxVerdict::kFrame) {
    FUZZ_CHECK(!truncated && (frame.size() == CAN_MTU || frame.size() == CANFD_MTU), "right size");
    FUZZ_CHECK(out.fd == (frame.size() == CANFD_MTU), "FD iff CANFD_MTU");
    FUZZ_CHECK(out.fd ? levelscan::bus::is_valid_fd_len(out.len) : out.len <= 8, "valid length");
    FUZZ_CHECK(!(out.fd && out.remote) && !(out.error && out.fd), "no impossible flag mix");
    FUZZ_CHECK(out.id <= (out.extended || out.error ? levelscan::bus::kExtIdMask
                                                    : levelscan::bus::kStdIdMask),
               "id within its format");
    // What we decoded encodes back (error frames are never sent).
    if (!out.error) {
      canfd_frame k{};
      std::size_t n = 0;
      FUZZ_CHECK(encode_kernel_frame(out, true, k, n) == levelscan::Status::kOk,
                 "a received frame can be sent");
      levelscan::bus::CanFrame back;
      FUZZ_CHECK(decode_kernel_frame(&k, n, false, back) == RxVerdict::kFrame, "re-decodes");
      FUZZ_CHECK(back.id == out.id && back.len == out.len && back.remote == out.remote &&
                     back.extended == out.extended && back.fd == out.fd,
                 "kernel frame round trip");
    }
  } else {
    FUZZ_CHECK(out.id == 0 && out.len == 0, "nothing decoded on a bad read");
  }

  std::vector<std::uint8_t> control = in.ConsumeRemainingBytes<std::uint8_t>();
  msghdr msg{};
  msg.msg_control = control.empty() ? nullptr : control.data();
  msg.msg_controllen = control.size();
  msg.msg_flags = truncated ? MSG_CTRUNC : 0;
  const RxControl rc = parse_rx_control(msg);
  if (truncated) FUZZ_CHECK(rc.truncated, "MSG_CTRUNC reported");
  return 0;
}
