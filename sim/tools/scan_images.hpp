#pragma once
/// Pictures of a scan for a person to look at (`--images DIR`): each plane's level image and an
/// overview of the whole view with the planes, the wall and the door outlined and labelled.
/// Images are drawn as seen from the scanner: v (Z for an X or Y scan) up, and for an X scan +Y
/// on the left.
#include <string>
#include <vector>

#include "levelscan/core/cloud_view.hpp"
#include "levelscan/core/level_scanner.hpp"
#include "levelscan/core/results.hpp"
#include "plane_rotation.hpp"

namespace levelscan::tools {

/// What the overview marks besides the planes; null pointers for a plain scan.
struct OverviewMarks {
  const WallReport* wall = nullptr;
  const DoorReport* door = nullptr;
  /// The forward view's clipped wall mask (wall plane's level-image frame), painted as the wall.
  const BitImage* wall_mask = nullptr;
  /// The cloud was rotated by Rz(h) * Ry(v) before the scan (self-alignment): so are the points.
  RotationDeg rotation_deg;
  std::string title;  ///< drawn along the top
};

/// Writes DIR/plane_<id>.png for every plane of the scanner's last scan: its level image at one
/// pixel per qD, the plane white, the level's other components grey. Appends the paths written.
bool write_plane_images(LevelScanner& scanner, const std::string& dir,
                        std::vector<std::string>& written, std::string& error);

/// Writes `path`: the cloud's points seen along the scan axis (grey), every plane tinted, the
/// wall (blue) and door (green) filled and outlined with their areas written beside them.
bool write_overview(LevelScanner& scanner, const CloudView& cloud, const OverviewMarks& marks,
                    const std::string& path, std::string& error);

}  // namespace levelscan::tools
