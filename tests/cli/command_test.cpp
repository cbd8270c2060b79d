// The built `levelscan` command run as a user runs it: on the bundled scans (text and JSON, wall
// and door against the truth), on bad files and bad parameters, with --images and record.
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <png.h>

#include "levelscan/protocol/scan_assembler.hpp"
#include "levelscan/sim/candump.hpp"
#include "levelscan/sim/point_io.hpp"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const std::string kExe = LEVELSCAN_EXE;
const std::string kSceneExe = LEVELSCAN_SCENE_EXE;
const fs::path kData = LEVELSCAN_DATA_DIR;

struct CmdRun {
  int rc = -1;
  std::string out, err;
  std::vector<std::string> err_lines() const {
    std::vector<std::string> lines;
    std::istringstream s(err);
    for (std::string l; std::getline(s, l);) lines.push_back(l);
    return lines;
  }
};

std::string slurp(const fs::path& p) {
  std::string out;
  std::FILE* f = std::fopen(p.c_str(), "rb");
  if (f == nullptr) return out;
  char buf[65536];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, f)) > 0;) out.append(buf, n);
  std::fclose(f);
  return out;
}

class Tmp {
 public:
  Tmp() : dir_(fs::temp_directory_path() / ("levelscan_cli_" + std::to_string(::getpid()))) {
    fs::create_directories(dir_);
  }
  ~Tmp() { fs::remove_all(dir_); }
  fs::path operator/(const std::string& name) const { return dir_ / name; }

 private:
  fs::path dir_;
};

Tmp& tmp() {
  static Tmp t;
  return t;
}

CmdRun levelscan(const std::string& args) {
  static int n = 0;
  const fs::path out = tmp() / ("out" + std::to_string(n) + ".txt");
  const fs::path err = tmp() / ("err" + std::to_string(n++) + ".txt");
  const std::string cmd = kExe + " " + args + " >" + out.string() + " 2>" + err.string();
  const int status = std::system(cmd.c_str());
  CmdRun r;
  r.rc = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

json truth_of(const std::string& name) {
  return json::parse(slurp(kData / (name + ".truth.json")));
}

const char* const kScans[] = {"office_door_flush", "corridor_opening", "lab_recessed", "blank_wall"};

class BundledScan : public ::testing::TestWithParam<const char*> {};

json scan_json(const fs::path& file) {
  const CmdRun r = levelscan("scan " + file.string() + " --json");
  EXPECT_EQ(r.rc, 0) << r.err;
  return json::parse(r.out);  // throws (fails the test) unless one valid JSON object
}

/// The number printed right after `prefix` in `text` (NaN when the prefix is missing): the text
/// rounds to 4 decimals from the float, the JSON prints the float's shortest form, so a value
/// on a rounding boundary may differ in the last printed digit.
double number_after(const std::string& text, const std::string& prefix) {
  const std::size_t at = text.find(prefix);
  if (at == std::string::npos) return std::nan("");
  return std::strtod(text.c_str() + at + prefix.size(), nullptr);
}

TEST_P(BundledScan, TextAgreesWithJson) {
  const fs::path file = kData / (std::string(GetParam()) + ".pcd");
  const CmdRun r = levelscan("scan " + file.string());
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;  // no progress notes when stderr is not a terminal
  EXPECT_NE(r.out.find("R(h;v)_deg"), std::string::npos);
  EXPECT_NE(r.out.find("Iphys(u;v)_m"), std::string::npos);
  const json j = scan_json(file);
  // One table row per plane, between the header and the wall line.
  const std::size_t header = r.out.find("R(h;v)_deg"), wall_at = r.out.find("\nwall: ");
  ASSERT_NE(wall_at, std::string::npos) << r.out;
  const std::size_t align_at = r.out.find("\nalignment: yaw ");
  ASSERT_NE(align_at, std::string::npos) << r.out;  // self-alignment is on by default
  EXPECT_EQ(static_cast<std::size_t>(std::count(r.out.begin() + static_cast<long>(header),
                                                r.out.begin() + static_cast<long>(align_at), '\n')),
            j["planes"].size());
  ASSERT_TRUE(j["wall"].is_object());
  EXPECT_NEAR(number_after(r.out, "\nwall: plane " + std::to_string(j["wall"]["plane"].get<int>()) + ", area "),
              j["wall"]["area_m2"].get<double>(), 1.5e-4)
      << r.out;
  if (j["door"].is_null()) {
    EXPECT_NE(r.out.find("\ndoor: none\n"), std::string::npos) << r.out;
  } else {
    EXPECT_NE(r.out.find("\ndoor: " + j["door"]["kind"].get<std::string>()), std::string::npos);
    const std::size_t door_at = r.out.find("\ndoor: ");
    EXPECT_NEAR(number_after(r.out.substr(door_at), "area "), j["door"]["area_m2"].get<double>(), 1.5e-4);
  }
}

TEST_P(BundledScan, JsonHasTheKeys) {
  const std::string name = GetParam();
  const fs::path file = kData / (name + ".pcd");
  const json j = scan_json(file);
  ASSERT_TRUE(j.is_object());
  for (const char* k : {"input", "params", "timing_ms", "planes", "wall", "door", "summary",
                        "capacities", "status", "forward", "workspace_bytes"}) {
    ASSERT_TRUE(j.contains(k)) << k;
  }
  EXPECT_EQ(j["status"], "ok");
  EXPECT_EQ(j["input"]["path"], file.string());
  const json truth = truth_of(name);
  EXPECT_EQ(j["input"]["points"], truth["counts"]["points"]);
  EXPECT_EQ(j["input"]["rejected"], 0);
  for (const char* k : {"axis", "lvlS", "lvlRS", "qD", "close", "open", "min_area_m2", "auto_tune"}) {
    EXPECT_TRUE(j["params"].contains(k)) << k;
  }
  EXPECT_EQ(j["params"]["axis"], "x");
  EXPECT_EQ(j["params"]["auto_tune"], true);
  EXPECT_EQ(j["params"]["project_from_origin"], true);
  EXPECT_EQ(j["params"]["self_align"], true);
  EXPECT_GT(j["forward"]["alignment"]["scans"].get<int>(), 0);
  EXPECT_EQ(j["forward"]["fov_clipped_px"], 0);  // the bundled scans' views hold their walls
  // A pan/tilt grid: its cells tile the wall and keep their size.
  EXPECT_GT(j["forward"]["cell_tiling"].get<double>(), 0.95);
  EXPECT_EQ(j["forward"]["cell_scale"].get<double>(), 1.0);
  // The alignment finds the scanner's yaw (the truth's sensor yaw) within half a degree.
  EXPECT_NEAR(j["forward"]["alignment"]["yaw_deg"].get<double>(), truth["scanner"]["yaw_deg"].get<double>(), 0.5);
  EXPECT_EQ(j["params"]["requested"]["qD"], 0.02);  // what was asked, before auto-tuning
  for (const char* k : {"load", "scan", "total"}) {
    ASSERT_TRUE(j["timing_ms"][k].is_number()) << k;
    EXPECT_GE(j["timing_ms"][k].get<double>(), 0.0);
  }
  EXPECT_GE(j["timing_ms"]["total"].get<double>(), j["timing_ms"]["scan"].get<double>());
  EXPECT_EQ(j["summary"]["points_in"], truth["counts"]["points"]);
  ASSERT_FALSE(j["planes"].empty());
  EXPECT_EQ(j["planes"].size(), j["summary"]["planes"].get<std::size_t>());
  std::size_t id = 0;
  for (const json& p : j["planes"]) {
    for (const char* k : {"id", "level_m", "area_m2", "origin_m", "mean_m", "var_m2", "std_m",
                          "mode_m", "points", "pixels", "bbox_min_m", "bbox_max_m"}) {
      ASSERT_TRUE(p.contains(k)) << k;
    }
    EXPECT_EQ(p["id"], id++);
    EXPECT_EQ(p["origin_m"].size(), 2u);
    EXPECT_EQ(p["std_m"].size(), 3u);
    // The planes were found in the self-aligned frame: R(h;v) = Rz(yaw) Ry(pitch).
    EXPECT_EQ(p["rotation_deg"]["h"], j["forward"]["alignment"]["yaw_deg"]);
    EXPECT_EQ(p["rotation_deg"]["v"], j["forward"]["alignment"]["pitch_deg"]);
    EXPECT_EQ(p["rotation_deg"]["roll"], j["forward"]["alignment"]["roll_deg"]);
    EXPECT_GT(p["area_m2"].get<double>(), 0.0);
    EXPECT_LE(p["std_m"][0].get<double>(), j["params"]["lvlS"].get<double>() + 1e-6);
    for (std::size_t a = 0; a < 3; ++a) {
      const double var = p["var_m2"][a];
      EXPECT_NEAR(var, std::pow(p["std_m"][a].get<double>(), 2), 2e-6 * (1 + var));  // 7 digits
      EXPECT_LE(p["bbox_min_m"][a].get<double>(), p["mean_m"][a].get<double>());
      EXPECT_GE(p["bbox_max_m"][a].get<double>(), p["mean_m"][a].get<double>());
    }
  }
  ASSERT_TRUE(j["wall"].is_object());
  const std::size_t wall_plane = j["wall"]["plane"];
  ASSERT_LT(wall_plane, j["planes"].size());
  if (j["door"].is_object()) {
    for (const char* k : {"kind", "area_m2", "width_m", "height_m", "hidden_m2", "level_m", "center_m", "position_m"}) {
      EXPECT_TRUE(j["door"].contains(k)) << k;
    }
    EXPECT_EQ(j["door"]["hidden_m2"], 0.0);  // nothing stands before the bundled scans' doors
  }
}

// Wall and door against the generator's truth, loosely: the accuracy goal is the core's (issue
// 3); this checks that what the command reports is the scan's wall and door.
TEST_P(BundledScan, WallAndDoorMatchTheTruth) {
  const std::string name = GetParam();
  const json j = scan_json(kData / (name + ".pcd"));
  const json truth = truth_of(name);
  ASSERT_TRUE(j["wall"].is_object());
  const double wall = j["wall"]["area_m2"], wall_true = truth["wall"]["visible_area_m2"];
  const bool door_kind_ok =
      truth["door"].is_null()
          ? j["door"].is_null()
          : j["door"].is_object() &&
                j["door"]["kind"] == (truth["door"]["kind"] == "opening" ? "opening" : "leaf");
  EXPECT_NEAR(wall, wall_true, 0.03 * wall_true);
  EXPECT_NEAR(j["wall"]["level_m"].get<double>(), truth["wall"]["distance_m"].get<double>(), 0.05);
  if (truth["door"].is_null()) {
    EXPECT_TRUE(j["door"].is_null()) << j["door"].dump();
    return;
  }
  ASSERT_TRUE(door_kind_ok) << j["door"].dump() << " vs " << truth["door"]["kind"];
  const double door = j["door"]["area_m2"], door_true = truth["door"]["visible_area_m2"];
  EXPECT_NEAR(door, door_true, 0.05 * door_true);
  EXPECT_NEAR(j["door"]["width_m"].get<double>(), truth["door"]["width_m"].get<double>(), 0.05);
  EXPECT_NEAR(j["door"]["height_m"].get<double>(), truth["door"]["height_m"].get<double>(), 0.05);
  const json& c = truth["door"]["center_sensor_m"];
  EXPECT_NEAR(j["door"]["position_m"][1].get<double>(), c[1].get<double>(), 0.05);
  EXPECT_NEAR(j["door"]["position_m"][2].get<double>(), c[2].get<double>(), 0.05);
}

INSTANTIATE_TEST_SUITE_P(Cli, BundledScan, ::testing::ValuesIn(kScans));

TEST(ScanCommand, RolledScannerIsLevelledAndTheDoorIsPlacedInTheSensorFrame) {
  // A scanner rolled by 3 degrees (levelscan-scene): the self-alignment reports the roll, the
  // planes carry it, and the door's position comes back in the sensor's own frame.
  const fs::path pcd = tmp() / "rolled.pcd";
  const std::string gen = kSceneExe + " --seed 41 --door opening --spacing-mm 12 --noise-mm 4 --yaw-deg 2 --pitch-deg -1 --roll-deg 3 --out " +
                          pcd.string() + " --quiet";
  ASSERT_EQ(std::system(gen.c_str()), 0);
  const json truth = json::parse(slurp(tmp() / "rolled.truth.json"));
  const json j = scan_json(pcd);
  ASSERT_TRUE(j["wall"].is_object());
  ASSERT_TRUE(j["door"].is_object());
  EXPECT_NEAR(j["forward"]["alignment"]["roll_deg"].get<double>(), truth["scanner"]["roll_deg"].get<double>(), 0.1);
  EXPECT_EQ(j["params"]["max_roll_deg"], 8.0);
  for (const json& p : j["planes"]) EXPECT_EQ(p["rotation_deg"]["roll"], j["forward"]["alignment"]["roll_deg"]);
  EXPECT_EQ(j["door"]["kind"], "opening");
  const double wall_true = truth["wall"]["visible_area_m2"];
  EXPECT_NEAR(j["wall"]["area_m2"].get<double>(), wall_true, 0.005 * wall_true);
  for (std::size_t a = 0; a < 3; ++a) {
    EXPECT_NEAR(j["door"]["position_m"][a].get<double>(), truth["door"]["center_sensor_m"][a].get<double>(), 0.03) << a;
  }
  // Without the roll correction the doorway's slanted sides are missed or the wall is off.
  const CmdRun off = levelscan("scan " + pcd.string() + " --json --max-roll 0");
  ASSERT_EQ(off.rc, 0) << off.err;
  const json k = json::parse(off.out);
  EXPECT_EQ(k["forward"]["alignment"]["roll_deg"], 0.0);
  const bool worse = !k["door"].is_object() || std::fabs(k["wall"]["area_m2"].get<double>() - wall_true) > 0.005 * wall_true;
  EXPECT_TRUE(worse);
  EXPECT_NE(levelscan("scan " + pcd.string() + " --max-roll -1").rc, 0);
}

TEST(ScanCommand, ADoorABoxPartlyHidesSaysWhatIsHidden) {
  // A flush leaf whose lower half a box hides (levelscan-scene --boxes-may-shadow-door): the
  // door's area is what the scan sees, hidden_m2 the rest of it, and the text says so too.
  const fs::path pcd = tmp() / "hidden-door.pcd";
  const std::string gen = kSceneExe + " --seed 50099 --boxes-may-shadow-door --out " + pcd.string() + " --quiet";
  ASSERT_EQ(std::system(gen.c_str()), 0);
  const json truth = json::parse(slurp(tmp() / "hidden-door.truth.json"));
  ASSERT_EQ(truth["door"]["kind"], "leaf_flush");
  const json j = scan_json(pcd);
  ASSERT_TRUE(j["door"].is_object());
  EXPECT_EQ(j["door"]["kind"], "leaf");
  const double seen = j["door"]["area_m2"], hidden = j["door"]["hidden_m2"];
  EXPECT_NEAR(seen, truth["door"]["visible_area_m2"].get<double>(), 0.015 * seen);
  EXPECT_GT(hidden, 0.3);
  EXPECT_NEAR(seen + hidden, truth["door"]["full_area_m2"].get<double>(), 0.05 * (seen + hidden));
  EXPECT_NEAR(j["door"]["height_m"].get<double>(), truth["door"]["height_m"].get<double>(), 0.05);
  const CmdRun r = levelscan("scan " + pcd.string());
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_NEAR(number_after(r.out, "door: objects in front hide "), hidden, 1e-4) << r.out;
}

TEST(ScanCommand, PlainScansAlongYAndZHaveNoWallOrDoor) {
  for (const char* axis : {"y", "z", "Z"}) {
    const CmdRun r = levelscan("scan " + (kData / "office_door_flush.pcd").string() + " --json --axis " + axis);
    ASSERT_EQ(r.rc, 0) << r.err;
    const json j = json::parse(r.out);
    EXPECT_EQ(j["params"]["axis"], std::string(1, static_cast<char>(std::tolower(axis[0]))));
    EXPECT_TRUE(j["wall"].is_null());
    EXPECT_TRUE(j["door"].is_null());
    EXPECT_FALSE(j["planes"].empty());
    EXPECT_EQ(j["params"]["auto_tune"], false);
    EXPECT_EQ(j["params"]["qD"], 0.02);
  }
  const CmdRun t = levelscan("scan " + (kData / "blank_wall.pcd").string() + " --axis z");
  ASSERT_EQ(t.rc, 0) << t.err;
  EXPECT_NE(t.out.find("wall: -"), std::string::npos);
}

TEST(ScanCommand, GivenTuningSwitchesAutoTuningOff) {
  const CmdRun r = levelscan("scan " + (kData / "office_door_flush.pcd").string() +
                          " --json --qD 0.01 --lvlS 0.04 --min-area 0.05");
  ASSERT_EQ(r.rc, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["params"]["auto_tune"], false);
  EXPECT_EQ(j["params"]["qD"], 0.01);
  EXPECT_EQ(j["params"]["close"], 1);  // default for the rest
  EXPECT_EQ(j["params"]["fill_holes_m2"], 0.0);
  EXPECT_EQ(j["params"]["lvlS"], 0.04);
  EXPECT_EQ(j["params"]["min_area_m2"], 0.05);
  for (const json& p : j["planes"]) EXPECT_GE(p["area_m2"].get<double>(), 0.05);
  EXPECT_TRUE(j["wall"].is_object());
}

TEST(ScanCommand, NoAlignKeepsTheInputFrame) {
  const CmdRun r = levelscan("scan " + (kData / "lab_recessed.pcd").string() + " --json --no-align");
  ASSERT_EQ(r.rc, 0) << r.err;
  const json j = json::parse(r.out);
  EXPECT_EQ(j["params"]["self_align"], false);
  EXPECT_EQ(j["forward"]["alignment"]["scans"], 0);
  for (const json& p : j["planes"]) EXPECT_EQ(p["rotation_deg"]["h"], 0.0);
  const CmdRun t = levelscan("scan " + (kData / "lab_recessed.pcd").string() + " --no-align");
  ASSERT_EQ(t.rc, 0) << t.err;
  EXPECT_EQ(t.out.find("\nalignment:"), std::string::npos);
}

TEST(ScanCommand, UnitsScaleToMetres) {
  // The same cloud written in millimetres gives the same planes.
  const levelscan::sim::ReadResult m = levelscan::sim::read_points((kData / "blank_wall.pcd").string());
  ASSERT_TRUE(m.ok());
  std::vector<float> mm(m.cloud.xyz);
  for (float& v : mm) v *= 1000.0f;
  const fs::path file = tmp() / "blank_wall_mm.pcd";
  ASSERT_TRUE(levelscan::sim::write_pcd(file.string(), levelscan::CloudView::interleaved(mm.data(), mm.size() / 3)).ok());
  const CmdRun a = levelscan("scan " + (kData / "blank_wall.pcd").string() + " --json");
  const CmdRun b = levelscan("scan " + file.string() + " --json --units mm");
  ASSERT_EQ(a.rc, 0);
  ASSERT_EQ(b.rc, 0) << b.err;
  const json ja = json::parse(a.out), jb = json::parse(b.out);
  EXPECT_EQ(jb["input"]["units"], "mm");
  EXPECT_NEAR(ja["wall"]["area_m2"].get<double>(), jb["wall"]["area_m2"].get<double>(), 0.01);
  EXPECT_EQ(b.err.find("--units"), std::string::npos) << b.err;
  // Read as metres it spans kilometres: the user hears of the likely unit, not only of its effects.
  const CmdRun c = levelscan("scan " + file.string() + " --quiet");
  EXPECT_NE(c.err.find("m; if its unit is mm or cm, give --units"), std::string::npos) << c.err;
}

TEST(ScanCommand, DecimateKeepsEveryNthPointAndSaysSo) {
  // A cloud beyond the core's point limit is refused with the --decimate that fits; with it, one
  // point in N of the file is analysed and the others are counted.
  const std::string f = (kData / "lab_recessed.pcd").string();
  const CmdRun a = levelscan("scan " + f + " --json");
  const CmdRun b = levelscan("scan " + f + " --json --decimate 2");
  ASSERT_EQ(a.rc, 0) << a.err;
  ASSERT_EQ(b.rc, 0) << b.err;
  const json ja = json::parse(a.out), jb = json::parse(b.out);
  const std::size_t n = ja["input"]["points"];
  EXPECT_FALSE(ja["input"].contains("decimate"));
  EXPECT_EQ(jb["input"]["points"], (n + 1) / 2);
  EXPECT_EQ(jb["input"]["decimate"], 2);
  EXPECT_EQ(jb["input"]["decimated_out"], n / 2);
  // Every other point of a scan's rows: a grid half as fine along them, the same wall and door.
  EXPECT_NEAR(jb["wall"]["area_m2"].get<double>(), ja["wall"]["area_m2"].get<double>(), 0.005 * ja["wall"]["area_m2"].get<double>());
  EXPECT_EQ(jb["door"]["kind"], ja["door"]["kind"]);
  EXPECT_NEAR(jb["door"]["area_m2"].get<double>(), ja["door"]["area_m2"].get<double>(), 0.015 * ja["door"]["area_m2"].get<double>());
  const CmdRun t = levelscan("scan " + f + " --decimate 2 --quiet");
  ASSERT_EQ(t.rc, 0) << t.err;
  EXPECT_NE(t.out.find("decimate: 1 point in 2 of the file kept, " + std::to_string(n / 2) + " left out"),
            std::string::npos)
      << t.out;
}

TEST(ScanCommand, ViewpointMovesAFilesPointsIntoTheSensorFrame) {
  // lab_recessed as a map would store it: the sensor 12.5 m out, turned 50 degrees about a
  // slanted axis, with its pose in VIEWPOINT (PCL's convention: p_file = R p_sensor + t).
  const levelscan::sim::ReadResult m = levelscan::sim::read_points((kData / "lab_recessed.pcd").string());
  ASSERT_TRUE(m.ok());
  const Eigen::Quaterniond q(Eigen::AngleAxisd(50.0 * M_PI / 180.0, Eigen::Vector3d(0.2, -0.3, 0.93).normalized()));
  const Eigen::Vector3d t(12.5, -3.25, 1.2);
  std::vector<float> world(m.cloud.xyz.size());
  for (std::size_t i = 0; i < world.size(); i += 3) {
    const Eigen::Vector3d p(m.cloud.xyz[i], m.cloud.xyz[i + 1], m.cloud.xyz[i + 2]);
    const Eigen::Vector3d w = q * p + t;
    for (int k = 0; k < 3; ++k) world[i + static_cast<std::size_t>(k)] = static_cast<float>(w[k]);
  }
  const fs::path file = tmp() / "lab_recessed_world.pcd";
  ASSERT_TRUE(levelscan::sim::write_pcd(file.string(), levelscan::CloudView::interleaved(world.data(), world.size() / 3)).ok());
  std::string bytes = slurp(file);
  char pose[200];
  std::snprintf(pose, sizeof pose, "VIEWPOINT %.17g %.17g %.17g %.17g %.17g %.17g %.17g", t.x(), t.y(), t.z(),
                q.w(), q.x(), q.y(), q.z());
  const std::size_t at = bytes.find("VIEWPOINT 0 0 0 1 0 0 0");
  ASSERT_NE(at, std::string::npos);
  bytes.replace(at, std::strlen("VIEWPOINT 0 0 0 1 0 0 0"), pose);
  std::ofstream(file, std::ios::binary) << bytes;

  const json a = scan_json(kData / "lab_recessed.pcd"), b = scan_json(file);
  EXPECT_EQ(b["input"]["viewpoint"]["applied"], true);
  EXPECT_FALSE(a["input"].contains("viewpoint"));
  const double wa = a["wall"]["area_m2"], wb = b["wall"]["area_m2"];
  EXPECT_NEAR(wb, wa, 0.002 * wa);
  ASSERT_FALSE(b["door"].is_null());
  EXPECT_EQ(b["door"]["kind"], a["door"]["kind"]);
  const double da = a["door"]["area_m2"], db = b["door"]["area_m2"];
  EXPECT_NEAR(db, da, 0.005 * da);
  const CmdRun text = levelscan("scan " + file.string());
  ASSERT_EQ(text.rc, 0) << text.err;
  EXPECT_NE(text.out.find("points moved into the sensor's frame"), std::string::npos) << text.out;
  // --file-frame keeps the map's frame, where no wall faces +X from the origin.
  const CmdRun kept = levelscan("scan " + file.string() + " --json --file-frame");
  ASSERT_EQ(kept.rc, 0) << kept.err;
  const json k = json::parse(kept.out);
  EXPECT_EQ(k["input"]["viewpoint"]["applied"], false);
  EXPECT_TRUE(k["wall"].is_null() || std::fabs(k["wall"]["area_m2"].get<double>() - wa) > 0.05 * wa);
}

/// A failure: non-zero exit, nothing on stdout, exactly one line on stderr containing `want`.
void expect_one_line_error(const CmdRun& r, const std::string& want) {
  EXPECT_NE(r.rc, 0);
  EXPECT_TRUE(r.out.empty()) << r.out;
  const std::vector<std::string> lines = r.err_lines();
  ASSERT_EQ(lines.size(), 1u) << r.err;
  EXPECT_NE(lines[0].find(want), std::string::npos) << lines[0];
}

TEST(ScanCommand, BadFilesGiveOneLineErrors) {
  const fs::path missing = tmp() / "no_such_file.pcd";
  expect_one_line_error(levelscan("scan " + missing.string()), missing.string());

  const fs::path garbage = tmp() / "garbage.pcd";
  {
    std::ofstream f(garbage, std::ios::binary);
    for (int i = 0; i < 4096; ++i) f.put(static_cast<char>((i * 7919) & 0xFF));
  }
  expect_one_line_error(levelscan("scan " + garbage.string()), garbage.string());

  const fs::path truncated = tmp() / "truncated.pcd";
  const std::string whole = slurp(kData / "blank_wall.pcd");
  {
    std::ofstream f(truncated, std::ios::binary);
    f.write(whole.data(), static_cast<std::streamsize>(whole.size() / 2));
  }
  const CmdRun t = levelscan("scan " + truncated.string() + " --json");
  expect_one_line_error(t, truncated.string());
  EXPECT_NE(t.err.find("byte"), std::string::npos) << t.err;

  const fs::path bad_text = tmp() / "bad.xyz";
  {
    std::ofstream f(bad_text);
    f << "1 2 3\n4 5 6\n7 eight 9\n";
  }
  const CmdRun b = levelscan("scan " + bad_text.string());
  expect_one_line_error(b, bad_text.string());
  EXPECT_NE(b.err.find("line 3"), std::string::npos) << b.err;

  const fs::path empty = tmp() / "empty.xyz";
  { std::ofstream f(empty); }
  expect_one_line_error(levelscan("scan " + empty.string()), empty.string());

  const fs::path nans = tmp() / "nans.xyz";
  {
    std::ofstream f(nans);
    f << "nan 1 2\n1 inf 2\n";
  }
  expect_one_line_error(levelscan("scan " + nans.string()), "NaN");
}

TEST(ScanCommand, BadParametersNameTheParameter) {
  const std::string f = (kData / "blank_wall.pcd").string();
  const struct {
    const char* args;
    const char* name;
  } cases[] = {
      {"--lvlS 0", "--lvlS"},        {"--lvlS -1", "--lvlS"},     {"--lvlS abc", "--lvlS"},
      {"--lvlS nan", "--lvlS"},      {"--lvlRS 0.5", "--lvlRS"},  {"--qD 0", "--qD"},
      {"--qD -0.01", "--qD"},        {"--qD 1e-7", "--qD"},       {"--close 99", "--close"},
      {"--open -1", "--open"},       {"--axis w", "--axis"},      {"--units km", "--units"},
      {"--min-area -1", "--min-area"}, {"--range 2 1", "--range"}, {"--range 1", "--range"},
      {"--fill-holes -2", "--fill-holes"}, {"--max-yaw 90", "--max-yaw"}, {"--max-pitch -1", "--max-pitch"}, {"--lvlS 1e-6", "--lvlS"}, {"--bogus", "--bogus"},
      {"--decimate 0", "--decimate"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.args);
    expect_one_line_error(levelscan("scan " + f + " " + c.args), c.name);
  }
  expect_one_line_error(levelscan(""), "subcommand");
  expect_one_line_error(levelscan("scan"), "FILE");
}

TEST(ScanCommand, HelpExplainsEveryOption) {
  const CmdRun top = levelscan("--help");
  EXPECT_EQ(top.rc, 0);
  EXPECT_NE(top.out.find("scan"), std::string::npos);
  EXPECT_NE(top.out.find("record"), std::string::npos);
  const CmdRun h = levelscan("scan --help");
  EXPECT_EQ(h.rc, 0);
  for (const char* opt : {"--axis", "--lvlS", "--lvlRS", "--qD", "--close", "--open", "--min-area",
                          "--units", "--json", "--images", "auto-tuning"}) {
    EXPECT_NE(h.out.find(opt), std::string::npos) << opt;
  }
}

struct PngInfo {
  bool ok = false;
  std::uint32_t width = 0, height = 0;
};

PngInfo read_png(const fs::path& path) {
  png_image img;
  std::memset(&img, 0, sizeof img);
  img.version = PNG_IMAGE_VERSION;
  PngInfo out;
  if (png_image_begin_read_from_file(&img, path.c_str()) == 0) return out;
  img.format = PNG_FORMAT_RGB;
  std::vector<std::uint8_t> px(PNG_IMAGE_SIZE(img));
  out.ok = png_image_finish_read(&img, nullptr, px.data(), 0, nullptr) != 0;
  out.width = img.width;
  out.height = img.height;
  return out;
}

TEST(ScanCommand, ImagesAreReadableByLibpng) {
  for (const char* axis : {"x", "z"}) {
    SCOPED_TRACE(axis);
    const fs::path dir = tmp() / (std::string("images_") + axis);
    const CmdRun r = levelscan("scan " + (kData / "corridor_opening.pcd").string() + " --json --axis " +
                            axis + " --images " + dir.string());
    ASSERT_EQ(r.rc, 0) << r.err;
    const json j = json::parse(r.out);
    const std::size_t planes = j["planes"].size();
    ASSERT_EQ(j["images"].size(), planes + 1);
    const PngInfo ov = read_png(dir / "overview.png");
    ASSERT_TRUE(ov.ok);
    EXPECT_GE(std::max(ov.width, ov.height), 400u);
    for (const json& p : j["planes"]) {
      char name[32];
      std::snprintf(name, sizeof name, "plane_%03u.png", p["id"].get<unsigned>());
      const PngInfo pi = read_png(dir / name);
      ASSERT_TRUE(pi.ok) << name;
      EXPECT_EQ(pi.width, p["image"]["width"].get<std::uint32_t>());
      EXPECT_EQ(pi.height, p["image"]["height"].get<std::uint32_t>());
    }
  }
  // A directory that cannot be made is a one-line error.
  const fs::path file_not_dir = tmp() / "plain_file";
  { std::ofstream f(file_not_dir); }
  expect_one_line_error(levelscan("scan " + (kData / "blank_wall.pcd").string() + " --images " +
                                  (file_not_dir / "sub").string()),
                        "--images");
}

/// `levelscan record`, read back with our candump reader and assembled by the protocol's
/// ScanAssembler, gives back the file's points within 1 mm.
void expect_record_round_trip(const std::string& extra, bool fd) {
  const fs::path points = kData / "lab_recessed.pcd";
  const fs::path log = tmp() / (fd ? "rec_fd.log" : "rec.log");
  const CmdRun r = levelscan("record " + points.string() + " --out " + log.string() + " " + extra);
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_NE(r.out.find("crc32 0x"), std::string::npos);
  const levelscan::sim::ReadResult src = levelscan::sim::read_points(points.string());
  ASSERT_TRUE(src.ok());
  const levelscan::sim::LogFile lf = levelscan::sim::read_log_file(log.string());
  ASSERT_EQ(lf.status, levelscan::Status::kOk);
  const std::size_t n = src.cloud.size();
  EXPECT_EQ(lf.records.size(), (fd ? (n + 9) / 10 : n) + 2);
  levelscan::protocol::ProtocolConfig cfg;
  cfg.fd = fd;
  std::vector<float> buf(3 * n);
  levelscan::protocol::ScanAssembler as(cfg, buf.data(), static_cast<std::uint32_t>(n));
  bool complete = false;
  std::uint64_t last = 0;
  for (const auto& rec : lf.records) {
    EXPECT_GE(rec.t_us, last);
    last = rec.t_us;
    EXPECT_EQ(rec.frame.fd, fd && rec.frame.len > 8);
    if (as.consume(rec.frame, rec.t_us).completed() != nullptr) complete = true;
  }
  ASSERT_TRUE(complete);
  ASSERT_EQ(as.scan().count, n);
  for (std::size_t i = 0; i < 3 * n; ++i) ASSERT_NEAR(buf[i], src.cloud.xyz[i], 0.00051f) << i;
  // Bus time: classic frames take ~111-135 us at 1 Mbit/s; FD with 10 points is far faster.
  const double per_point_us = static_cast<double>(last) / static_cast<double>(n);
  if (fd) {
    EXPECT_LT(per_point_us, 20.0);
  } else {
    EXPECT_GT(per_point_us, 110.0);
    EXPECT_LT(per_point_us, 136.0);
  }
}

TEST(RecordCommand, ClassicRoundTrip) { expect_record_round_trip("", false); }
TEST(RecordCommand, FdRoundTrip) { expect_record_round_trip("--fd", true); }

TEST(RecordCommand, OptionsAndBadInput) {
  const fs::path log = tmp() / "opts.log";
  const fs::path pts = tmp() / "few.xyz";
  {
    std::ofstream f(pts);
    f << "1 2 3\n-1.5 0.25 2\n";
  }
  const CmdRun r = levelscan("record " + pts.string() + " --out " + log.string() +
                          " --iface vcan3 --node 2 --base-id 0x400 --rate-hz 100 --t0 10 --seq 7");
  ASSERT_EQ(r.rc, 0) << r.err;
  const std::string text = slurp(log);
  EXPECT_EQ(text.rfind("(0000000010.010000) vcan3 440#", 0), 0u) << text;
  EXPECT_NE(text.find("(0000000010.020000) vcan3 442#"), std::string::npos) << text;
  EXPECT_NE(text.find("(0000000010.040000) vcan3 441#"), std::string::npos) << text;

  expect_one_line_error(levelscan("record " + pts.string()), "--out");
  expect_one_line_error(levelscan("record " + pts.string() + " --out " + log.string() + " --base-id 0x7F0"),
                        "--base-id");
  expect_one_line_error(levelscan("record " + pts.string() + " --out " + log.string() + " --node 300"),
                        "--node");
  expect_one_line_error(levelscan("record " + pts.string() + " --out " + log.string() +
                                  " --iface name_far_too_long"), "--iface");
  // NaN records cannot go on the wire: they are left out, and the user is told how many.
  const fs::path with_nan = tmp() / "nan.xyz";
  {
    std::ofstream f(with_nan);
    f << "1 2 3\nnan 0 0\n-1.5 0.25 2\n0 inf 1\n";
  }
  const CmdRun skipped = levelscan("record " + with_nan.string() + " --out " + log.string());
  ASSERT_EQ(skipped.rc, 0) << skipped.err;
  EXPECT_NE(skipped.out.find(": 2 points in 4 frames"), std::string::npos) << skipped.out;
  EXPECT_NE(skipped.err.find("nan.xyz: 2 NaN/Inf records not sent"), std::string::npos) << skipped.err;
  const fs::path far = tmp() / "far.xyz";
  {
    std::ofstream f(far);
    f << "1 2 3\n100 0 0\n";
  }
  expect_one_line_error(levelscan("record " + far.string() + " --out " + log.string()), "point 1");
  expect_one_line_error(levelscan("record " + (tmp() / "missing.pcd").string() + " --out " + log.string()),
                        "missing.pcd");
  expect_one_line_error(levelscan("record " + pts.string() + " --out /nonexistent_dir/x.log"),
                        "/nonexistent_dir/x.log");
}

}  // namespace
