// The recorded scans under sim/data/: they read back, match their truth, and the command stored
// in each truth file regenerates them byte for byte.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "levelscan/sim/point_io.hpp"

namespace {

const char* const kScans[] = {"office_door_flush", "corridor_opening", "lab_recessed",
                              "blank_wall"};

std::string slurp(const std::string& path) {
  std::string out;
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) return out;
  char buf[65536];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) out.append(buf, n);
  std::fclose(f);
  return out;
}

std::vector<std::string> split_words(const std::string& text) {
  std::vector<std::string> words;
  std::string w;
  for (char c : text) {
    if (c == ' ') {
      if (!w.empty()) words.push_back(w);
      w.clear();
    } else {
      w += c;
    }
  }
  if (!w.empty()) words.push_back(w);
  return words;
}

nlohmann::json truth_of(const std::string& path) {
  const std::string text = slurp(path);
  EXPECT_FALSE(text.empty()) << path;
  return nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
}

// Same keys, same strings and integers, floating-point values within 1e-9 relative (the truth is
// an integral: a change in summation order may move its last bits).
bool same_truth(const nlohmann::json& a, const nlohmann::json& b, const std::string& where,
                std::string* diff) {
  if (a.is_number_float() || b.is_number_float()) {
    if (!a.is_number() || !b.is_number()) return *diff = where, false;
    const double x = a.get<double>();
    const double y = b.get<double>();
    if (std::fabs(x - y) <= 1e-9 * std::max(1.0, std::fabs(x))) return true;
    return *diff = where, false;
  }
  if (a.type() != b.type() || a.size() != b.size()) return *diff = where, false;
  if (a.is_object()) {
    for (auto it = a.begin(); it != a.end(); ++it) {
      if (!b.contains(it.key())) return *diff = where + "." + it.key(), false;
      if (!same_truth(it.value(), b[it.key()], where + "." + it.key(), diff)) return false;
    }
    return true;
  }
  if (a.is_array()) {
    for (std::size_t i = 0; i < a.size(); ++i) {
      if (!same_truth(a[i], b[i], where + "[" + std::to_string(i) + "]", diff)) return false;
    }
    return true;
  }
  if (a != b) return *diff = where, false;
  return true;
}

TEST(RecordedScans, ReadBackAndMatchTheirTruth) {
  for (const char* name : kScans) {
    const std::string base = std::string(LEVELSCAN_DATA_DIR) + "/" + name;
    const levelscan::sim::ReadResult r = levelscan::sim::read_points(base + ".pcd");
    ASSERT_TRUE(r.ok()) << r.error;
    const nlohmann::json t = truth_of(base + ".truth.json");
    ASSERT_FALSE(t.is_discarded()) << name;
    EXPECT_EQ(r.cloud.size(), t["counts"]["points"].get<std::size_t>()) << name;
    EXPECT_LE(slurp(base + ".pcd").size(), 3u * 1024u * 1024u) << name << " over 3 MB";
    const double wall = t["wall"]["visible_area_m2"].get<double>();
    EXPECT_GT(wall, 5.0) << name;
    EXPECT_LE(wall, t["wall"]["full_area_m2"].get<double>() + 1e-9) << name;
    if (!t["door"].is_null()) {
      EXPECT_GT(t["door"]["visible_area_m2"].get<double>(), 1.5) << name;
    }
  }
}

TEST(RecordedScans, RegenerateBitForBit) {
  for (const char* name : kScans) {
    const std::string base = std::string(LEVELSCAN_DATA_DIR) + "/" + name;
    const nlohmann::json t = truth_of(base + ".truth.json");
    ASSERT_FALSE(t.is_discarded()) << name;
    const std::vector<std::string> argv = split_words(t["command"].get<std::string>());
    ASSERT_GE(argv.size(), 3u);
    ASSERT_EQ(argv[0], "levelscan-scene");
    std::string cmd = std::string("'") + LEVELSCAN_SCENE_TOOL + "' --quiet";
    const std::string out_dir = std::string(LEVELSCAN_SCRATCH_DIR) + "/";
    for (std::size_t i = 1; i < argv.size(); ++i) {
      std::string a = argv[i];
      if (a.rfind("sim/data/", 0) == 0) a = out_dir + a.substr(9);
      cmd += " '" + a + "'";
    }
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
    EXPECT_TRUE(slurp(out_dir + name + ".pcd") == slurp(base + ".pcd")) << name << ": cloud differs";
    nlohmann::json again = truth_of(out_dir + name + ".truth.json");
    nlohmann::json shipped = t;
    again.erase("command");
    shipped.erase("command");
    std::string diff;
    EXPECT_TRUE(same_truth(again, shipped, "truth", &diff)) << name << ": differs at " << diff;
  }
}

int run_tool(const std::string& args) {
  const std::string cmd = std::string("'") + LEVELSCAN_SCENE_TOOL + "' --quiet " + args +
                          " 2>/dev/null";
  return std::system(cmd.c_str());
}

TEST(SceneTool, RejectsBadInputWithNonZeroExit) {
  const std::string out = std::string(LEVELSCAN_SCRATCH_DIR) + "/bad.pcd";
  EXPECT_NE(run_tool("--door bogus --out " + out), 0);
  EXPECT_NE(run_tool("--spacing-mm abc --out " + out), 0);
  EXPECT_NE(run_tool("--noise-mm -3 --out " + out), 0);
  EXPECT_NE(run_tool("--dropout 1.5 --out " + out), 0);
  EXPECT_NE(run_tool("--yaw-deg 90 --out " + out), 0);
  EXPECT_NE(run_tool("--spacing-mm 0.0001 --out " + out), 0);
  EXPECT_NE(run_tool("--boxes 9 --out " + out), 0);
  EXPECT_NE(run_tool("--tilt-per-pan-step 0 --out " + out), 0);
  EXPECT_NE(run_tool("--tilt-per-pan-step nan --out " + out), 0);
  EXPECT_NE(run_tool("--tilt-per-pan-step 1e9 --out " + out), 0);
  EXPECT_NE(run_tool("--angle-jitter 0.6 --out " + out), 0);
  EXPECT_NE(run_tool("--angle-jitter -1 --out " + out), 0);
  EXPECT_NE(run_tool("--projection fisheye --out " + out), 0);
  EXPECT_NE(run_tool("--windows 5 --out " + out), 0);
  EXPECT_NE(run_tool("--windows -1 --out " + out), 0);
  EXPECT_NE(run_tool("--windows 1 --window-back-m -2 --out " + out), 0);
  EXPECT_NE(run_tool("--door-side-m -0.1 --out " + out), 0);
  EXPECT_NE(run_tool("--door-side-m nan --out " + out), 0);
  EXPECT_NE(run_tool("--seed 1"), 0) << "--out is required";
  EXPECT_NE(run_tool("--out " + std::string(LEVELSCAN_SCRATCH_DIR) + "/no/such/dir/x.pcd"), 0);
  EXPECT_NE(run_tool("--out " + std::string(LEVELSCAN_SCRATCH_DIR) + "/x.unknown"), 0);
}

TEST(SceneTool, WritesCloudAndTruthInEveryFormat) {
  for (const char* ext : {".pcd", ".ply", ".xyz"}) {
    const std::string base = std::string(LEVELSCAN_SCRATCH_DIR) + "/fmt";
    ASSERT_EQ(run_tool("--seed 5 --door opening --spacing-mm 25 --out " + base + ext), 0) << ext;
    const levelscan::sim::ReadResult r = levelscan::sim::read_points(base + ext);
    ASSERT_TRUE(r.ok()) << r.error;
    const nlohmann::json t = truth_of(base + ".truth.json");
    ASSERT_FALSE(t.is_discarded());
    EXPECT_EQ(r.cloud.size(), t["counts"]["points"].get<std::size_t>()) << ext;
    EXPECT_EQ(t["door"]["kind"], "opening");
    EXPECT_NEAR(t["scanner"]["spacing_m"].get<double>(), 0.025, 1e-12);
    for (const char* key : {"wall", "door", "scanner", "scene", "counts", "points_per_surface"}) {
      EXPECT_TRUE(t.contains(key)) << key;
    }
  }
}

TEST(SceneTool, PinholeProjection) {
  const std::string base = std::string(LEVELSCAN_SCRATCH_DIR) + "/proj";
  ASSERT_EQ(run_tool("--seed 5 --spacing-mm 25 --out " + base + ".pcd"), 0);
  nlohmann::json t = truth_of(base + ".truth.json");
  EXPECT_FALSE(t["scanner"].contains("projection")) << "the default writes no key";
  ASSERT_EQ(run_tool("--seed 5 --spacing-mm 25 --projection pinhole --out " + base + ".pcd"), 0);
  t = truth_of(base + ".truth.json");
  EXPECT_EQ(t["scanner"]["projection"], "pinhole");
  EXPECT_GE(t["scanner"]["pan_deg"][0].get<double>(), -45.0);
  EXPECT_LE(t["scanner"]["tilt_deg"][1].get<double>(), 35.0);
  ASSERT_EQ(run_tool("--seed 5 --spacing-mm 25 --projection pinhole --pinhole-full-image "
                     "--pinhole-max-pan-deg 40 --pinhole-max-tilt-deg 30 --out " + base + ".pcd"),
            0);
  t = truth_of(base + ".truth.json");
  EXPECT_EQ(t["scanner"]["pan_deg"], nlohmann::json::array({-40.0, 40.0}));
  EXPECT_EQ(t["scanner"]["tilt_deg"], nlohmann::json::array({-30.0, 30.0}));
}

TEST(SceneTool, DoorNextToACorner) {
  const std::string base = std::string(LEVELSCAN_SCRATCH_DIR) + "/side";
  ASSERT_EQ(run_tool("--seed 5 --door opening --door-side-m 0.08 --out " + base + ".pcd"), 0);
  const nlohmann::json t = truth_of(base + ".truth.json");
  const double half = 0.5 * t["wall"]["width_m"].get<double>();
  const double centre = std::fabs(t["door"]["center_room_m"][1].get<double>());
  EXPECT_NEAR(half - centre - 0.5 * t["door"]["width_m"].get<double>(), 0.08, 1e-9);
}

TEST(SceneTool, Windows) {
  const std::string base = std::string(LEVELSCAN_SCRATCH_DIR) + "/win";
  ASSERT_EQ(run_tool("--seed 5 --spacing-mm 25 --out " + base + ".pcd"), 0);
  const nlohmann::json closed = truth_of(base + ".truth.json");
  EXPECT_FALSE(closed.contains("windows")) << "the default writes no key";
  ASSERT_EQ(run_tool("--seed 5 --spacing-mm 25 --windows 2 --window-back-m 0 --out " + base + ".pcd"), 0);
  const nlohmann::json t = truth_of(base + ".truth.json");
  ASSERT_TRUE(t.contains("windows"));
  ASSERT_EQ(t["windows"]["holes"].size(), 2u);
  EXPECT_EQ(t["windows"]["back_depth_m"].get<double>(), 0.0);
  double area = 0;
  for (const auto& w : t["windows"]["holes"]) area += w["width_m"].get<double>() * w["height_m"].get<double>();
  EXPECT_NEAR(t["windows"]["area_m2"].get<double>(), area, 1e-12);
  // The same room: the windows are neither wall nor points (nothing behind them).
  EXPECT_EQ(t["wall"]["width_m"], closed["wall"]["width_m"]);
  EXPECT_NEAR(t["wall"]["full_area_m2"].get<double>(), closed["wall"]["full_area_m2"].get<double>() - area, 1e-9);
  EXPECT_LT(t["wall"]["visible_area_m2"].get<double>(), closed["wall"]["visible_area_m2"].get<double>());
  EXPECT_LT(t["counts"]["points"].get<std::size_t>(), closed["counts"]["points"].get<std::size_t>());
}

}  // namespace
