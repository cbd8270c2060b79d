// cli_decode_frames FRAMES.json POINTS [--units m|cm|mm]: decodes the frames python-can read from
// a `levelscan record` log with the protocol codec (ScanAssembler) and checks they give back the
// point file's points within 1 mm, in order, with a matching count and CRC. Exit 0 when they do.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "levelscan/protocol/scan_assembler.hpp"
#include "levelscan/sim/point_io.hpp"

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: cli_decode_frames FRAMES.json POINTS [--units m|cm|mm]\n");
    return 2;
  }
  levelscan::sim::Units units = levelscan::sim::Units::kMetres;
  if (argc >= 5 && std::string(argv[3]) == "--units" && !levelscan::sim::parse_units(argv[4], &units)) {
    std::fprintf(stderr, "bad --units\n");
    return 2;
  }
  const levelscan::sim::ReadResult src = levelscan::sim::read_points(argv[2], units);
  if (!src.ok()) {
    std::fprintf(stderr, "%s\n", src.error.c_str());
    return 1;
  }
  std::ifstream f(argv[1]);
  const nlohmann::json frames = nlohmann::json::parse(f, nullptr, false);
  if (!frames.is_array()) {
    std::fprintf(stderr, "%s: not a JSON array\n", argv[1]);
    return 1;
  }
  const std::size_t n = src.cloud.size();
  bool fd = false;
  for (const auto& j : frames) fd = fd || j["fd"].get<bool>();
  levelscan::protocol::ProtocolConfig cfg;
  cfg.fd = fd;
  std::vector<float> buf(3 * n + 3);
  levelscan::protocol::ScanAssembler as(cfg, buf.data(), static_cast<std::uint32_t>(n + 1));
  bool complete = false;
  for (const auto& j : frames) {
    levelscan::bus::CanFrame fr;
    fr.id = j["id"].get<std::uint32_t>();
    fr.extended = j["ext"].get<bool>();
    fr.fd = j["fd"].get<bool>();
    fr.brs = j["brs"].get<bool>();
    const std::string hex = j["data"].get<std::string>();
    fr.len = static_cast<std::uint8_t>(hex.size() / 2);
    for (std::size_t i = 0; i < fr.len; ++i) {
      fr.data[i] = static_cast<std::uint8_t>(std::stoul(hex.substr(2 * i, 2), nullptr, 16));
    }
    const auto t_us = static_cast<std::uint64_t>(std::llround(j["t"].get<double>() * 1e6));
    const levelscan::protocol::AssemblerEvents ev = as.consume(fr, t_us);
    if (const auto* d = ev.dropped()) {
      std::fprintf(stderr, "scan dropped: %s after %u points\n", levelscan::protocol::to_string(d->reason),
                   d->points_received);
      return 1;
    }
    if (ev.completed() != nullptr) complete = true;
  }
  if (!complete || as.scan().count != n) {
    std::fprintf(stderr, "no complete scan of %zu points (complete %d, got %u)\n", n, complete,
                 as.scan().count);
    return 1;
  }
  double worst = 0;
  for (std::size_t i = 0; i < 3 * n; ++i) {
    worst = std::max(worst, std::fabs(static_cast<double>(buf[i]) - static_cast<double>(src.cloud.xyz[i])));
  }
  std::printf("cli_decode_frames: %zu points, %zu frames, worst error %.4f mm\n", n, frames.size(),
              worst * 1e3);
  return worst <= 0.00051 ? 0 : 1;
}
