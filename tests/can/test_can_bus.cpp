// The interface's pure parts: filters, frame checks, error-frame decoding and accounting.
#include <gtest/gtest.h>

#include <array>

#include "levelscan/can/can_bus.hpp"
#include "levelscan/can/can_error.hpp"

namespace levelscan::can {
namespace {

bus::CanFrame data_frame(std::uint32_t id, bool extended = false, std::uint8_t len = 0) {
  bus::CanFrame f;
  f.id = id;
  f.extended = extended;
  f.len = len;
  return f;
}

TEST(CanFilter, MatchesIdUnderMaskAndFormat) {
  const CanFilter f{0x120, 0x7F0, false};
  EXPECT_TRUE(filter_accepts(f, data_frame(0x120)));
  EXPECT_TRUE(filter_accepts(f, data_frame(0x12F)));
  EXPECT_FALSE(filter_accepts(f, data_frame(0x130)));
  EXPECT_FALSE(filter_accepts(f, data_frame(0x120, true)));  // extended never matches a std filter
  const CanFilter ext{0x18DA0000u, 0x1FFF0000u, true};
  EXPECT_TRUE(filter_accepts(ext, data_frame(0x18DA00F1u, true)));
  EXPECT_FALSE(filter_accepts(ext, data_frame(0x18DB00F1u, true)));
  EXPECT_FALSE(filter_accepts(ext, data_frame(0x00DA, false)));
}

TEST(CanFilter, RemoteFramesMatchLikeDataAndErrorFramesBypass) {
  const CanFilter f{0x100, 0x7FF, false};
  bus::CanFrame remote = data_frame(0x100, false, 2);
  remote.remote = true;
  EXPECT_TRUE(filter_accepts(f, remote));
  bus::CanFrame error = make_error_frame(err::kBusOff);
  EXPECT_TRUE(filter_accepts(f, error));
  EXPECT_TRUE(filters_accept(Span<const CanFilter>(), error));
}

TEST(CanFilter, EmptyListAcceptsNoDataFrame) {
  EXPECT_FALSE(filters_accept(Span<const CanFilter>(), data_frame(0x1)));
  const std::array<CanFilter, 2> list{CanFilter{0x1, 0x7FF, false}, CanFilter{0x2, 0x7FF, false}};
  EXPECT_TRUE(filters_accept(list, data_frame(0x2)));
  EXPECT_FALSE(filters_accept(list, data_frame(0x3)));
}

TEST(CanFilter, CheckRejectsBitsBeyondTheFormat) {
  EXPECT_EQ(check_filter({0x7FF, 0x7FF, false}), Status::kOk);
  EXPECT_EQ(check_filter({0x800, 0x7FF, false}), Status::kInvalidArgument);
  EXPECT_EQ(check_filter({0x000, 0xFFF, false}), Status::kInvalidArgument);
  EXPECT_EQ(check_filter({0x1FFFFFFF, 0x1FFFFFFF, true}), Status::kOk);
  EXPECT_EQ(check_filter({0x20000000, 0, true}), Status::kInvalidArgument);
  EXPECT_EQ(check_filter({0, 0x20000000, true}), Status::kInvalidArgument);
}

TEST(CheckFrameForSend, ClassicLengthsAndIds) {
  for (std::uint8_t len = 0; len <= 8; ++len) {
    EXPECT_EQ(check_frame_for_send(data_frame(0x7FF, false, len), false), Status::kOk);
  }
  EXPECT_EQ(check_frame_for_send(data_frame(0x1, false, 9), true), Status::kInvalidArgument);
  EXPECT_EQ(check_frame_for_send(data_frame(0x800, false, 1), true), Status::kInvalidArgument);
  EXPECT_EQ(check_frame_for_send(data_frame(0x1FFFFFFF, true, 1), true), Status::kOk);
  EXPECT_EQ(check_frame_for_send(data_frame(0x20000000, true, 1), true), Status::kInvalidArgument);
}

TEST(CheckFrameForSend, FdLengthsFlagsAndBusCapability) {
  for (int len = 0; len <= 70; ++len) {
    bus::CanFrame f = data_frame(0x10, false, static_cast<std::uint8_t>(len));
    f.fd = true;
    const Status expected = (len <= 64 && bus::is_valid_fd_len(static_cast<std::uint8_t>(len)))
                                ? Status::kOk
                                : Status::kInvalidArgument;
    EXPECT_EQ(check_frame_for_send(f, true), expected) << "len " << len;
    EXPECT_EQ(check_frame_for_send(f, false), Status::kInvalidArgument) << "FD on classic bus";
  }
  bus::CanFrame fd_remote = data_frame(0x10);
  fd_remote.fd = fd_remote.remote = true;
  EXPECT_EQ(check_frame_for_send(fd_remote, true), Status::kInvalidArgument);
  bus::CanFrame classic_brs = data_frame(0x10);
  classic_brs.brs = true;
  EXPECT_EQ(check_frame_for_send(classic_brs, true), Status::kInvalidArgument);
  bus::CanFrame classic_esi = data_frame(0x10);
  classic_esi.esi = true;
  EXPECT_EQ(check_frame_for_send(classic_esi, true), Status::kInvalidArgument);
  EXPECT_EQ(check_frame_for_send(make_error_frame(err::kAck), true), Status::kInvalidArgument);
}

TEST(ErrorFrame, DecodeEveryClassAndItsData) {
  bus::CanFrame f = make_error_frame(err::kAllClasses, err::kCrtlRxOverflow, 12, 34);
  f.data[2] = 0x04;
  f.data[3] = 0x0A;
  f.data[4] = 0x05;
  const ErrorFrameInfo info = decode_error_frame(f);
  EXPECT_EQ(info.classes, err::kAllClasses);
  EXPECT_EQ(info.controller, err::kCrtlRxOverflow);
  EXPECT_EQ(info.protocol_type, 0x04);
  EXPECT_EQ(info.protocol_location, 0x0A);
  EXPECT_EQ(info.transceiver, 0x05);
  EXPECT_TRUE(info.has_counters);
  EXPECT_EQ(info.tx_error_count, 12);
  EXPECT_EQ(info.rx_error_count, 34);
}

TEST(ErrorFrame, DataOnlyReadForItsClassAndWithinLen) {
  bus::CanFrame f = make_error_frame(err::kCnt | err::kCrtl, 0x10, 200, 100);
  f.len = 7;  // data[7] missing: read as zero
  const ErrorFrameInfo info = decode_error_frame(f);
  EXPECT_EQ(info.controller, 0x10);
  EXPECT_EQ(info.tx_error_count, 200);
  EXPECT_EQ(info.rx_error_count, 0);
  bus::CanFrame g = make_error_frame(err::kAck, 0x10);  // data[1] set but no kCrtl class
  EXPECT_EQ(decode_error_frame(g).controller, 0);
  EXPECT_EQ(decode_error_frame(data_frame(0x40)).classes, 0u);  // not an error frame
}

TEST(ErrorFrame, StateTransitions) {
  using S = CanErrorState;
  auto info = [](std::uint32_t cls, std::uint8_t ctrl = 0) {
    return decode_error_frame(make_error_frame(cls, ctrl));
  };
  EXPECT_EQ(next_error_state(S::kErrorActive, info(err::kCrtl, err::kCrtlTxWarning)),
            S::kErrorWarning);
  EXPECT_EQ(next_error_state(S::kErrorActive, info(err::kCrtl, err::kCrtlRxWarning)),
            S::kErrorWarning);
  EXPECT_EQ(next_error_state(S::kErrorWarning, info(err::kCrtl, err::kCrtlRxPassive)),
            S::kErrorPassive);
  EXPECT_EQ(next_error_state(S::kErrorActive,
                             info(err::kCrtl, err::kCrtlTxPassive | err::kCrtlTxWarning)),
            S::kErrorPassive);
  EXPECT_EQ(next_error_state(S::kErrorPassive, info(err::kBusOff | err::kCrtl, err::kCrtlActive)),
            S::kBusOff);
  EXPECT_EQ(next_error_state(S::kBusOff, info(err::kRestarted)), S::kErrorActive);
  EXPECT_EQ(next_error_state(S::kErrorPassive, info(err::kCrtl, err::kCrtlActive)),
            S::kErrorActive);
  EXPECT_EQ(next_error_state(S::kErrorPassive, info(err::kCrtl, err::kCrtlRxOverflow)),
            S::kErrorPassive);
  EXPECT_EQ(next_error_state(S::kBusOff, info(err::kAck | err::kProt)), S::kBusOff);
  EXPECT_STREQ(to_string(S::kBusOff), "bus_off");
  EXPECT_STREQ(to_string(S::kErrorActive), "error_active");
}

TEST(ErrorFrame, AccountingCountsEachClass) {
  CanCounters c;
  CanErrorState s = CanErrorState::kErrorActive;
  const std::uint32_t singles[] = {err::kTxTimeout, err::kLostArb,  err::kProt,     err::kTrx,
                                   err::kAck,       err::kBusError, err::kRestarted};
  for (std::uint32_t cls : singles)
    s = account_error_frame(decode_error_frame(make_error_frame(cls)), s, c);
  EXPECT_EQ(c.error_frames, 7u);
  EXPECT_EQ(c.tx_timeouts, 1u);
  EXPECT_EQ(c.lost_arbitration, 1u);
  EXPECT_EQ(c.protocol_violations, 1u);
  EXPECT_EQ(c.transceiver_errors, 1u);
  EXPECT_EQ(c.ack_errors, 1u);
  EXPECT_EQ(c.bus_errors, 1u);
  EXPECT_EQ(c.restarts, 1u);
  EXPECT_EQ(c.bus_off, 0u);
  EXPECT_EQ(c.controller_problems, 0u);

  s = account_error_frame(
      decode_error_frame(make_error_frame(err::kCrtl, err::kCrtlRxOverflow | err::kCrtlTxOverflow)),
      s, c);
  EXPECT_EQ(c.controller_problems, 1u);
  EXPECT_EQ(c.controller_rx_overflow, 1u);
  EXPECT_EQ(c.controller_tx_overflow, 1u);
  // Entering a state counts once; staying there does not count again.
  for (int i = 0; i < 3; ++i) {
    s = account_error_frame(decode_error_frame(make_error_frame(err::kCrtl, err::kCrtlTxWarning)),
                            s, c);
  }
  EXPECT_EQ(c.error_warning, 1u);
  s = account_error_frame(decode_error_frame(make_error_frame(err::kCrtl, err::kCrtlTxPassive)), s,
                          c);
  EXPECT_EQ(c.error_passive, 1u);
  s = account_error_frame(decode_error_frame(make_error_frame(err::kBusOff)), s, c);
  s = account_error_frame(decode_error_frame(make_error_frame(err::kBusOff)), s, c);
  EXPECT_EQ(s, CanErrorState::kBusOff);
  EXPECT_EQ(c.bus_off, 1u);
  s = account_error_frame(decode_error_frame(make_error_frame(err::kCnt, 0, 250, 7)), s, c);
  EXPECT_EQ(c.tx_error_count, 250);
  EXPECT_EQ(c.rx_error_count, 7);
}

}  // namespace
}  // namespace levelscan::can
