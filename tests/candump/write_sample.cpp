// Writes a candump log of many varied frames with levelscan::sim::LogWriter, plus a JSON list of
// the frames, for check_python_can.py to read back with python-can. Usage: write_sample LOG JSON
#include <cstdio>
#include <random>
#include <string>

#include <nlohmann/json.hpp>

#include "levelscan/sim/candump.hpp"

using levelscan::Status;
using levelscan::sim::Direction;
using levelscan::sim::LogRecord;

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: write_sample OUT.log OUT.json\n");
    return 2;
  }
  std::mt19937 rng(7);
  levelscan::sim::LogWriter writer;
  if (writer.open(argv[1]) != Status::kOk) return 1;
  nlohmann::json frames = nlohmann::json::array();
  const std::uint8_t fd_lens[] = {0, 1, 5, 8, 12, 16, 20, 24, 32, 48, 64};
  const char* ifaces[] = {"vcan0", "can1", "can-fd_long0"};
  std::uint64_t t_us = 1436509052249713ull;
  for (int i = 0; i < 600; ++i) {
    LogRecord r;
    t_us += 1 + rng() % 2'000'000;
    r.t_us = i == 0 ? 0 : t_us;
    static_cast<void>(r.set_interface(ifaces[rng() % 3]));
    r.direction = static_cast<Direction>(rng() % 3);
    auto& f = r.frame;
    const int kind = i % 6;  // 0,1 classic std/ext, 2 remote, 3,4 FD, 5 error
    f.extended = kind == 1 || (kind >= 2 && kind <= 4 && rng() % 2 == 0);
    f.id = static_cast<std::uint32_t>(rng()) & (f.extended ? 0x1FFFFFFFu : 0x7FFu);
    if (i < 6) f.id = f.extended ? 0x1FFFFFFFu : 0x7FFu;
    if (kind == 2) {
      f.remote = true;
      f.len = static_cast<std::uint8_t>(rng() % 9);
    } else if (kind == 3 || kind == 4) {
      f.fd = true;
      f.brs = rng() % 2 == 0;
      f.esi = rng() % 2 == 0;
      f.len = fd_lens[rng() % 11];
    } else if (kind == 5) {
      f.error = true;
      f.extended = false;
      f.id = (rng() % 2 == 0 ? 0x80u : 0u) | (1u << (rng() % 7));  // with/without BUSERROR
      f.len = 8;
      r.direction = Direction::kNone;  // candump writes no direction on error frames
    } else {
      f.len = static_cast<std::uint8_t>(rng() % 9);
    }
    if (!f.remote) {
      for (std::uint8_t k = 0; k < f.len; ++k) f.data[k] = static_cast<std::uint8_t>(rng());
    }
    if (writer.write(r) != Status::kOk) {
      std::fprintf(stderr, "write_sample: frame %d not written\n", i);
      return 1;
    }
    std::string hex;
    char b[3];
    for (std::uint8_t k = 0; k < (f.remote ? 0 : f.len); ++k) {
      std::snprintf(b, sizeof(b), "%02x", f.data[k]);
      hex += b;
    }
    frames.push_back({{"t_us", r.t_us}, {"interface", std::string(r.interface_name())},
                      {"id", f.id}, {"extended", f.extended}, {"remote", f.remote},
                      {"fd", f.fd}, {"brs", f.brs}, {"esi", f.esi}, {"error", f.error},
                      {"len", f.len}, {"data", hex},
                      {"direction", static_cast<int>(r.direction)}});
  }
  if (writer.close() != Status::kOk) return 1;
  std::FILE* jf = std::fopen(argv[2], "w");
  if (jf == nullptr) return 1;
  const std::string text = frames.dump(1);
  std::fwrite(text.data(), 1, text.size(), jf);
  std::fclose(jf);
  return 0;
}
