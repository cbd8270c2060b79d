// `levelscan decompose` end to end: the paper-like cloud written as a PCD in centimetres, run
// with --units cm; the table, the JSON (normal, centroid_m, timing_ms.total), the images, and
// one-line errors with a non-zero exit for bad options.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "levelscan/sim/point_io.hpp"
#include "paper_cloud.hpp"

namespace levelscan {
namespace {

struct Output {
  int status = -1;
  std::string out;
};

Output run(const std::string& args) {
  const std::string cmd = std::string(LEVELSCAN_CLI) + " " + args + " 2>&1";
  Output o;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return o;
  char buf[4096];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) o.out.append(buf, n);
  const int st = pclose(p);
  o.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return o;
}

// One file per test process: CTest runs each test in its own process, two at a time, and a
// shared file was rewritten by one while another read it ("empty file", CI, session 20).
const std::string& paper_pcd() {
  static const std::string path = [] {
    std::filesystem::create_directories(LEVELSCAN_SCRATCH_DIR);
    const std::string f = std::string(LEVELSCAN_SCRATCH_DIR) + "/paper_cm." + std::to_string(getpid()) + ".pcd";
    const testing::PaperCloud c = testing::make_paper_cloud();
    const sim::WriteResult w = sim::write_pcd(f, CloudView::interleaved(c.xyz_cm.data(), c.size()));
    EXPECT_TRUE(w.ok()) << w.error;
    return f;
  }();
  static const struct RemoveAtExit {
    ~RemoveAtExit() {
      std::error_code ec;
      std::filesystem::remove(path, ec);
    }
  } remove_at_exit;
  return path;
}

TEST(DecomposeCli, JsonCarriesNormalsCentroidsAndTotalTime) {
  const Output o = run("decompose " + paper_pcd() + " --units cm --step-h 10 --step-v 10 --threads 2 --json");
  ASSERT_EQ(o.status, 0) << o.out;
  const nlohmann::json j = nlohmann::json::parse(o.out);
  EXPECT_EQ(j["command"], "decompose");
  EXPECT_EQ(j["status"], "ok");
  EXPECT_EQ(j["input"]["units"], "cm");
  EXPECT_EQ(j["params"]["threads"], 2);
  EXPECT_EQ(j["summary"]["orientations"], 36 * 18);
  EXPECT_GT(j["timing_ms"]["total"].get<double>(), 0.0);
  EXPECT_GE(j["timing_ms"]["total"].get<double>(), j["timing_ms"]["decompose"].get<double>());
  ASSERT_EQ(j["planes"].size(), 9u);
  const auto& floor = j["planes"][0];  // the largest: the floor plate, 5.1 m2 at z = 0.2 m
  EXPECT_NEAR(floor["area_m2"].get<double>(), 5.096, 0.25);
  EXPECT_NEAR(floor["centroid_m"][2].get<double>(), 0.20, 0.01);
  EXPECT_NEAR(std::fabs(floor["normal"][2].get<double>()), 1.0, 1e-3);
  for (const auto& p : j["planes"]) {
    const double nx = p["normal"][0], ny = p["normal"][1], nz = p["normal"][2];
    EXPECT_NEAR(nx * nx + ny * ny + nz * nz, 1.0, 1e-5);
    EXPECT_EQ(p["centroid_m"].size(), 3u);
    EXPECT_GE(p["outline_m"].size(), 3u);
    EXPECT_TRUE(p.contains("rotation_deg") && p.contains("origin_m") && p.contains("std_m"));
  }
}

TEST(DecomposeCli, DecimateKeepsEveryNthPoint) {
  const Output o = run("decompose " + paper_pcd() + " --units cm --step-h 20 --step-v 20 --decimate 3 --json");
  ASSERT_EQ(o.status, 0) << o.out;
  const nlohmann::json j = nlohmann::json::parse(o.out);
  const std::size_t n = testing::make_paper_cloud().size();
  EXPECT_EQ(j["input"]["points"], (n + 2) / 3);
  EXPECT_EQ(j["input"]["decimate"], 3);
  EXPECT_EQ(j["input"]["decimated_out"], n - (n + 2) / 3);
  EXPECT_GE(j["planes"].size(), 8u);  // the paper cloud's 9 planes, a third of their points each
}

TEST(DecomposeCli, TableAndImages) {
  const std::string dir = std::string(LEVELSCAN_SCRATCH_DIR) + "/images";
  std::filesystem::remove_all(dir);
  const Output o = run("decompose " + paper_pcd() + " --units cm --step-h 20 --step-v 20 --images " + dir);
  ASSERT_EQ(o.status, 0) << o.out;
  EXPECT_NE(o.out.find("R(h;v)_deg"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("normal(x;y;z)"), std::string::npos) << o.out;
  EXPECT_TRUE(std::filesystem::exists(dir + "/plane_000.png"));
  EXPECT_TRUE(std::filesystem::exists(dir + "/top_view.png"));
}

TEST(DecomposeCli, BadOptionsFailWithOneLine) {
  for (const char* bad : {"--step-h 0", "--step-v -5", "--step-h nan", "--step-v 200", "--lvlS 0",
                          "--qD -1", "--merge-overlap 0", "--units km", "--decimate 0"}) {
    const Output o = run("decompose " + paper_pcd() + " " + bad);
    EXPECT_NE(o.status, 0) << bad;
    EXPECT_NE(o.out.find("levelscan"), std::string::npos) << bad << ": " << o.out;
    EXPECT_LE(std::count(o.out.begin(), o.out.end(), '\n'), 2) << bad << ": " << o.out;
  }
  const Output missing = run("decompose /nonexistent/cloud.pcd");
  EXPECT_NE(missing.status, 0);
}

}  // namespace
}  // namespace levelscan
