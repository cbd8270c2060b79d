#include "levelscan/core/decompose.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include <Eigen/Eigenvalues>

namespace levelscan {

namespace {

constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
constexpr std::uint32_t kDroppedSlot = kNone - 1;
constexpr double kPi = 3.14159265358979323846;
constexpr std::uint32_t kMaxCandidatesLimit = 1u << 20;
constexpr std::uint32_t kMaxMaskWordsLimit = 1u << 26;
constexpr std::uint32_t kZModeBins = 4096;  // bins of lvlS/8 for the z' mode (clamped beyond)
constexpr int kMaxMergePasses = 8;
constexpr int kAreaPhases = 4;  // grid phases per axis averaged for a final plane's area
constexpr std::uint32_t kMergeTouchPoints = 3;  // points on a root's mask that make a candidate touch it

bool finite3(float x, float y, float z) { return std::isfinite(x) && std::isfinite(y) && std::isfinite(z); }

std::uint32_t grid_count(float step_deg, double turn_deg) {
  const double s = static_cast<double>(step_deg);
  auto n = static_cast<std::uint64_t>(std::ceil(turn_deg / s));
  while (n > 1 && static_cast<double>(n - 1) * s >= turn_deg) --n;
  if (n == 0) n = 1;
  return static_cast<std::uint32_t>(std::min<std::uint64_t>(n, 0xFFFFFFFFu));
}

Eigen::Vector3f rotate_t(const Eigen::Matrix3f& r, const Eigen::Vector3f& p) {
  // p' = R^T p: each rotated coordinate is a column of R dotted with p.
  return {r(0, 0) * p.x() + r(1, 0) * p.y() + r(2, 0) * p.z(),
          r(0, 1) * p.x() + r(1, 1) * p.y() + r(2, 1) * p.z(),
          r(0, 2) * p.x() + r(1, 2) * p.y() + r(2, 2) * p.z()};
}

bool caps_valid(const DecomposeCapacities& c) {
  return c.scan.valid() && c.max_candidates >= 1 && c.max_candidates <= kMaxCandidatesLimit &&
         c.max_planes >= 1 && c.max_planes <= kMaxPlanesLimit && c.max_mask_words >= 1 &&
         c.max_mask_words <= kMaxMaskWordsLimit;
}

DecomposeCapacities tiny_caps() {
  DecomposeCapacities c;
  c.scan = Capacities{1, 64, 8, 1, 1, 1};
  c.max_candidates = 1;
  c.max_planes = 1;
  c.max_mask_words = 1;
  return c;
}

}  // namespace

Status validate(const DecomposeParams& p) {
  if (!(std::isfinite(p.step_h_deg) && std::isfinite(p.step_v_deg) &&
        std::isfinite(p.merge_angle_deg) && std::isfinite(p.merge_overlap) &&
        std::isfinite(p.merge_slab_m))) {
    return Status::kInvalidArgument;
  }
  if (!(p.step_h_deg > 0 && p.step_h_deg <= 360.0f && p.step_v_deg > 0 && p.step_v_deg <= 180.0f)) {
    return Status::kInvalidArgument;
  }
  const std::uint64_t n = static_cast<std::uint64_t>(grid_count(p.step_h_deg, 360.0)) *
                          grid_count(p.step_v_deg, 180.0);
  if (n > kMaxOrientations) return Status::kInvalidArgument;
  if (!(p.merge_angle_deg >= 0 && p.merge_angle_deg <= 90.0f)) return Status::kInvalidArgument;
  if (!(p.merge_overlap > 0 && p.merge_overlap <= 1.0f)) return Status::kInvalidArgument;
  if (p.merge_slab_m < 0) return Status::kInvalidArgument;
  return validate(p.scan);
}

Orientation OrientationGrid::at(std::uint32_t index) const {
  Orientation o;
  if (nh == 0) return o;
  const std::uint32_t ih = index % nh, iv = index / nh;
  o.h_deg = static_cast<float>(static_cast<double>(ih) * static_cast<double>(step_h_deg));
  o.v_deg = static_cast<float>(static_cast<double>(iv) * static_cast<double>(step_v_deg));
  return o;
}

Result<OrientationGrid> make_orientation_grid(float step_h_deg, float step_v_deg) {
  DecomposeParams p;
  p.step_h_deg = step_h_deg;
  p.step_v_deg = step_v_deg;
  if (const Status s = validate(p); s != Status::kOk) return s;
  OrientationGrid g;
  g.nh = grid_count(step_h_deg, 360.0);
  g.nv = grid_count(step_v_deg, 180.0);
  g.step_h_deg = step_h_deg;
  g.step_v_deg = step_v_deg;
  return g;
}

Eigen::Matrix3f decompose_rotation(float h_deg, float v_deg) {
  const double h = static_cast<double>(h_deg) * kPi / 180.0;
  const double v = static_cast<double>(v_deg) * kPi / 180.0;
  const double ch = std::cos(h), sh = std::sin(h), cv = std::cos(v), sv = std::sin(v);
  Eigen::Matrix3d rz, ry;
  rz << ch, -sh, 0, sh, ch, 0, 0, 0, 1;
  ry << cv, 0, sv, 0, 1, 0, -sv, 0, cv;
  return (rz * ry).cast<float>();
}

Decomposer::Decomposer(const DecomposeCapacities& caps)
    : caps_(caps_valid(caps) ? caps : tiny_caps()),
      ok_(caps_valid(caps)),
      scanner_(caps_.scan),
      lent_(scanner_.label_scratch()) {
  const std::size_t np = caps_.scan.max_points;
  const std::size_t nc = caps_.max_candidates;
  best_slot_.resize(np);
  best_area_.resize(np);
  labels_.resize(np);
  point_idx_.resize(np);
  pool_.resize(nc);
  owners_.resize(nc);
  free_.resize(nc);
  map_.resize(nc);
  order_.resize(nc);
  offsets_.resize(nc + 1);
  members_.resize(nc);
  root_of_.resize(nc);
  next_member_.resize(nc);
  fits_.resize(nc);
  masks_.resize(nc);
  slot_of_plane_.resize(caps_.scan.max_planes);
  dropped_plane_.resize(caps_.scan.max_planes);
  plane_area_.resize(caps_.scan.max_planes + 1u);
  mask_words_.resize(caps_.max_mask_words);
  const std::size_t words = caps_.scan.max_image_pixels / 64u + caps_.scan.max_image_side + 1u;
  image_.resize(words);
  const std::size_t lines = 2u * (caps_.scan.max_image_side + 1u) + 2u;
  hull_x_.resize(lines);
  hull_y_.resize(lines);
  line_x_.resize(lines);
  line_y_.resize(lines);
  mode_bins_.resize(2u * caps_.scan.max_image_side + kZModeBins);
  planes_.resize(caps_.max_planes);
  staging_.resize(caps_.max_planes);
  plane_root_.resize(caps_.max_planes);
  staging_root_.resize(caps_.max_planes);
}

Decomposer::~Decomposer() = default;

std::size_t Decomposer::workspace_bytes() const {
  const std::size_t u32 = sizeof(std::uint32_t);
  return scanner_.workspace_bytes() +
         (best_slot_.capacity() + point_idx_.capacity()) * u32 + labels_.capacity() * sizeof(std::int16_t) +
         (best_area_.capacity() + plane_area_.capacity()) * sizeof(float) +
         pool_.capacity() * sizeof(Candidate) +
         (owners_.capacity() + free_.capacity() + map_.capacity() + order_.capacity() +
          offsets_.capacity() + members_.capacity() + root_of_.capacity() + next_member_.capacity() +
          slot_of_plane_.capacity() + mode_bins_.capacity() + plane_root_.capacity() + staging_root_.capacity()) * u32 +
         dropped_plane_.capacity() + fits_.capacity() * sizeof(Fit) + masks_.capacity() * sizeof(Mask) +
         (mask_words_.capacity() + image_.capacity()) * sizeof(std::uint64_t) +
         (hull_x_.capacity() + hull_y_.capacity() + line_x_.capacity() + line_y_.capacity()) *
             sizeof(std::int32_t) +
         (planes_.capacity() + staging_.capacity()) * sizeof(DecomposedPlane) + sizeof(*this);
}

bool Decomposer::better(float area, std::uint32_t o, std::uint16_t plane, const Candidate& c) {
  if (area != c.area_m2) return area > c.area_m2;
  if (o != c.orientation) return o < c.orientation;
  return plane < c.plane;
}

std::uint32_t Decomposer::alloc_slot() {
  if (nfree_ == 0) return kNone;
  return free_[--nfree_];
}

void Decomposer::release(std::uint32_t slot) {
  if (--owners_[slot] == 0) free_[nfree_++] = slot;
}

Status Decomposer::begin(const CloudView& cloud, const DecomposeParams& params) {
  begun_ = finished_ = false;
  summary_ = DecomposeSummary{};
  npoints_ = 0;
  if (!ok_) return summary_.status = Status::kInvalidArgument;
  if (const Status s = validate(params); s != Status::kOk) return summary_.status = s;
  const Result<OrientationGrid> g = make_orientation_grid(params.step_h_deg, params.step_v_deg);
  if (!g.ok()) return summary_.status = g.status();
  grid_ = *g;
  params_ = params;
  scan_ = params.scan;
  scan_.axis = Axis::kZ;
  scan_.label_points = true;
  scan_.has_range = false;
  scan_.project_from_origin = false;

  const std::size_t n_in = cloud.size();
  summary_.points_in = static_cast<std::uint32_t>(std::min<std::size_t>(n_in, 0xFFFFFFFFu));
  npoints_ = static_cast<std::uint32_t>(std::min<std::size_t>(n_in, caps_.scan.max_points));
  summary_.points_over_capacity = summary_.points_in - npoints_;
  std::uint32_t rejected = 0;
  for (std::uint32_t i = 0; i < npoints_; ++i) {
    rejected += finite3(cloud.x(i), cloud.y(i), cloud.z(i)) ? 0u : 1u;
  }
  summary_.points_rejected = rejected;
  summary_.orientations = grid_.count();
  cloud_ = cloud;
  std::fill(best_slot_.begin(), best_slot_.begin() + npoints_, kNone);
  std::fill(best_area_.begin(), best_area_.begin() + npoints_, -std::numeric_limits<float>::infinity());
  std::fill(labels_.begin(), labels_.begin() + npoints_, kNoLabel);
  const std::uint32_t nc = caps_.max_candidates;
  std::fill(owners_.begin(), owners_.end(), 0u);
  for (std::uint32_t k = 0; k < nc; ++k) free_[k] = nc - 1 - k;  // slot 0 is handed out first
  nfree_ = nc;
  begun_ = true;
  return Status::kOk;
}

Status Decomposer::scan_orientations(std::uint32_t first, std::uint32_t count) {
  if (!begun_ || finished_) return Status::kInvalidArgument;
  const std::uint32_t total = grid_.count();
  if (first > total || count > total - first) return Status::kOutOfRange;
  // p' = R^T p, each coordinate a row of R^T dotted with p from left to right in the scanner.
  const CloudView points = cloud_.slice(0, npoints_);
  for (std::uint32_t o = first; o < first + count; ++o) {
    const Orientation ori = grid_.at(o);
    const Eigen::Matrix3f rt = decompose_rotation(ori.h_deg, ori.v_deg).transpose();
    const Status s = scanner_.scan(points, scan_, rt);
    if (s == Status::kResourceExhausted) {
      ++summary_.scans_exhausted;
    } else if (s != Status::kOk) {
      return summary_.status = s;
    }
    ++summary_.orientations_scanned;
    summary_.levels += scanner_.summary().levels;
    const Span<const PlaneStats> planes = scanner_.planes();
    summary_.candidates_seen += planes.size();
    if (planes.empty()) continue;
    std::fill(slot_of_plane_.begin(), slot_of_plane_.begin() + static_cast<std::ptrdiff_t>(planes.size()), kNone);
    std::fill(dropped_plane_.begin(), dropped_plane_.begin() + static_cast<std::ptrdiff_t>(planes.size()), 0);
    // Eq. 10 across orientations: the scan's labels already hold each point's largest plane of
    // this orientation; it replaces the point's candidate when it beats it. Most points it cannot
    // beat, and the area compare rejects them (and unlabelled ones, NaN) without a branch on the label.
    plane_area_[0] = std::numeric_limits<float>::quiet_NaN();
    for (std::size_t pid = 0; pid < planes.size(); ++pid) plane_area_[pid + 1] = planes[pid].area_m2;
    const Span<const std::int16_t> labels = scanner_.labels();
    for (std::uint32_t i = 0; i < npoints_; ++i) {
      const float area = plane_area_[static_cast<std::size_t>(labels[i] + 1)];
      if (!(area >= best_area_[i])) continue;
      const auto pid = static_cast<std::uint16_t>(labels[i]);
      const std::uint32_t cur = best_slot_[i];
      if (cur != kNone && !better(area, o, pid, pool_[cur])) continue;
      std::uint32_t slot = slot_of_plane_[pid];
      if (slot == kNone) {
        slot = alloc_slot();
        if (slot == kNone) {
          if (!dropped_plane_[pid]) ++summary_.candidates_dropped;
          dropped_plane_[pid] = 1;
          continue;
        }
        Candidate& c = pool_[slot];
        c.orientation = o;
        c.plane = pid;
        c.area_m2 = area;
        c.level_m = planes[pid].level_m;
        c.level_index = planes[pid].level_index;
        slot_of_plane_[pid] = slot;
      }
      if (cur != kNone) release(cur);
      best_slot_[i] = slot;
      best_area_[i] = area;
      ++owners_[slot];
    }
  }
  return Status::kOk;
}

Status Decomposer::absorb(const Decomposer& other) {
  if (&other == this || !begun_ || finished_ || !other.begun_ || other.finished_) {
    return Status::kInvalidArgument;
  }
  if (other.npoints_ != npoints_ || other.cloud_.size() != cloud_.size() ||
      other.cloud_.channel(Axis::kX) != cloud_.channel(Axis::kX) || other.grid_.nh != grid_.nh ||
      other.grid_.nv != grid_.nv || other.caps_.max_candidates != caps_.max_candidates) {
    return Status::kInvalidArgument;
  }
  std::fill(map_.begin(), map_.end(), kNone);
  for (std::uint32_t i = 0; i < npoints_; ++i) {
    const std::uint32_t os = other.best_slot_[i];
    if (os == kNone) continue;
    const Candidate& oc = other.pool_[os];
    const std::uint32_t cur = best_slot_[i];
    if (cur != kNone && !better(oc.area_m2, oc.orientation, oc.plane, pool_[cur])) continue;
    std::uint32_t slot = map_[os];
    if (slot == kDroppedSlot) continue;
    if (slot == kNone) {
      slot = alloc_slot();
      if (slot == kNone) {
        map_[os] = kDroppedSlot;
        ++summary_.candidates_dropped;
        continue;
      }
      pool_[slot] = oc;
      map_[os] = slot;
    }
    if (cur != kNone) release(cur);
    best_slot_[i] = slot;
    best_area_[i] = oc.area_m2;
    ++owners_[slot];
  }
  summary_.orientations_scanned += other.summary_.orientations_scanned;
  summary_.scans_exhausted += other.summary_.scans_exhausted;
  summary_.levels += other.summary_.levels;
  summary_.candidates_seen += other.summary_.candidates_seen;
  summary_.candidates_dropped += other.summary_.candidates_dropped;
  return Status::kOk;
}

template <typename F>
void Decomposer::for_each_root_point(std::uint32_t root, F&& f) const {
  for (std::uint32_t m = root; m != kNone; m = next_member_[m]) {
    for (std::uint32_t k = offsets_[m]; k < offsets_[m + 1]; ++k) f(point_idx_[k]);
  }
}

Decomposer::Fit Decomposer::fit_points(std::uint32_t root, const Eigen::Vector3f& dir) const {
  Fit fit;
  std::uint32_t n = 0;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for_each_root_point(root, [&](std::uint32_t i) {
    sum += cloud_.point(i).cast<double>();
    ++n;
  });
  fit.normal = dir.cast<double>();
  if (n == 0) return fit;
  fit.centroid = sum / n;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for_each_root_point(root, [&](std::uint32_t i) {
    const Eigen::Vector3d d = cloud_.point(i).cast<double>() - fit.centroid;
    cov.noalias() += d * d.transpose();
  });
  cov /= n;
  if (n < 3) return fit;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
  if (es.info() != Eigen::Success) return fit;
  const Eigen::Vector3d& ev = es.eigenvalues();  // ascending
  Eigen::Vector3d nrm = es.eigenvectors().col(0);
  if (nrm.dot(dir.cast<double>()) < 0) nrm = -nrm;
  fit.normal = nrm.normalized();
  fit.rms = std::sqrt(std::max(ev[0], 0.0));
  // Enough points to be a plane of its own, spread well beyond its thickness both ways: its
  // normal means something. Smaller fragments cannot stand alone and may join any plane.
  fit.planar = n >= std::max<std::uint32_t>(scan_.min_points, 6) && ev[1] >= 9.0 * std::max(ev[0], 1e-12);
  return fit;
}

void Decomposer::fill_small_holes(const BitImage& img, const BitImage& inverted) {
  const double qd = static_cast<double>(scan_.qD_m);
  // Too fragmented to fill: the holes stay, which only lowers the area.
  (void)fill_enclosed_holes(img, inverted, static_cast<double>(scan_.fill_holes_max_m2) / (qd * qd),
                            lent_.runs, lent_.parent, lent_.row_first_run, lent_.shapes);
}

Status Decomposer::raster_points(std::uint32_t root, const Eigen::Matrix3f& r, bool only_root,
                                 Raster& out, float dx, float dy) {
  const float inv_q = 1.0f / scan_.qD_m;
  float xmin = std::numeric_limits<float>::infinity(), xmax = -xmin, ymin = xmin, ymax = -xmin;
  auto each = [&](auto&& f) {
    if (!only_root) {
      for_each_root_point(root, f);
      return;
    }
    for (std::uint32_t k = offsets_[root]; k < offsets_[root + 1]; ++k) f(point_idx_[k]);
  };
  const Eigen::Vector3f shift(dx, dy, 0.0f);
  each([&](std::uint32_t i) {
    const Eigen::Vector3f q = rotate_t(r, cloud_.point(i)) + shift;
    xmin = std::min(xmin, q.x());
    xmax = std::max(xmax, q.x());
    ymin = std::min(ymin, q.y());
    ymax = std::max(ymax, q.y());
  });
  if (!(xmin <= xmax && ymin <= ymax)) return Status::kNotFound;
  // The core's grid: pixels on multiples of qD, a pad of close + open + 1 pixels around.
  const int pad = scan_.close_px + scan_.open_px + 1;
  const double gx = static_cast<double>(std::floor(xmin * inv_q)) - pad;
  const double gy = static_cast<double>(std::floor(ymin * inv_q)) - pad;
  const double wd = static_cast<double>(std::floor(xmax * inv_q)) - gx + 1 + pad;
  const double hd = static_cast<double>(std::floor(ymax * inv_q)) - gy + 1 + pad;
  if (!(wd <= caps_.scan.max_image_side && hd <= caps_.scan.max_image_side &&
        static_cast<double>(BitImage::words_for(static_cast<std::uint32_t>(wd), 1)) * hd <=
            static_cast<double>(image_.size()))) {
    return Status::kResourceExhausted;
  }
  out.gx = static_cast<std::int64_t>(gx);
  out.gy = static_cast<std::int64_t>(gy);
  out.width = static_cast<std::uint32_t>(wd);
  out.height = static_cast<std::uint32_t>(hd);
  const BitImage img(image_.data(), out.width, out.height);
  img.clear();
  const std::int64_t wmax = out.width - 1, hmax = out.height - 1;
  each([&](std::uint32_t i) {
    const Eigen::Vector3f q = rotate_t(r, cloud_.point(i)) + shift;
    const auto cx = static_cast<std::int64_t>(std::floor(q.x() * inv_q)) - out.gx;
    const auto cy = static_cast<std::int64_t>(std::floor(q.y() * inv_q)) - out.gy;
    img.set(static_cast<std::uint32_t>(std::min(std::max<std::int64_t>(cx, 0), wmax)),
            static_cast<std::uint32_t>(std::min(std::max<std::int64_t>(cy, 0), hmax)));
  });
  const BitImage tmp(lent_.image_words.data(), out.width, out.height);
  close_image(img, tmp, scan_.close_px);
  open_image(img, tmp, scan_.open_px);
  if (scan_.fill_holes_max_m2 > 0) fill_small_holes(img, tmp);
  return Status::kOk;
}

void Decomposer::build_roots(std::uint32_t nroots) {
  mask_used_ = 0;
  const int reach = std::min(std::max(scan_.close_px, scan_.open_px) + 1, kMaxKernelRadius);
  for (std::uint32_t j = 0; j < nroots; ++j) {
    const std::uint32_t r = members_[j];
    const Orientation ori = grid_.at(pool_[order_[r]].orientation);
    const Eigen::Matrix3f rot = decompose_rotation(ori.h_deg, ori.v_deg);
    fits_[r] = fit_points(r, rot.col(2));
    masks_[r] = Mask{};
    std::uint32_t pts = 0;
    for_each_root_point(r, [&](std::uint32_t) { ++pts; });
    if (pts < scan_.min_points) continue;  // too small to take others in
    Raster ras;
    if (raster_points(r, rot, false, ras) != Status::kOk) {
      ++summary_.masks_dropped;
      continue;
    }
    const std::uint32_t words = BitImage::words_for(ras.width, ras.height);
    if (words > mask_words_.size() - mask_used_) {
      ++summary_.masks_dropped;
      continue;
    }
    Mask& mk = masks_[r];
    mk.gx = ras.gx;
    mk.gy = ras.gy;
    mk.width = ras.width;
    mk.height = ras.height;
    mk.word0 = mask_used_;
    mk.valid = true;
    mask_used_ += words;
    // Dilated by the morphology's reach: where points of the same surface may still lie.
    const BitImage src(image_.data(), ras.width, ras.height);
    const BitImage dst(mask_words_.data() + mk.word0, ras.width, ras.height);
    dilate(src, dst, reach);
  }
}

bool Decomposer::on_plane(std::uint32_t cand, std::uint32_t root) const {
  const Fit& fr = fits_[root];
  const Fit& fc = fits_[cand];
  const double cos_max = std::cos(static_cast<double>(params_.merge_angle_deg) * kPi / 180.0);
  if (fc.planar && std::fabs(fc.normal.dot(fr.normal)) < cos_max) return false;
  const Mask& mk = masks_[root];
  if (!mk.valid) return false;
  std::uint32_t n = 0;
  for (std::uint32_t m = cand; m != kNone; m = next_member_[m]) n += offsets_[m + 1] - offsets_[m];
  if (n == 0) return false;
  const Candidate& rc = pool_[order_[root]];
  const Orientation ori = grid_.at(rc.orientation);
  const Eigen::Matrix3f r = decompose_rotation(ori.h_deg, ori.v_deg);
  const double slab = params_.merge_slab_m > 0 ? static_cast<double>(params_.merge_slab_m)
                                               : static_cast<double>(scan_.lvlS_m);
  const float inv_q = 1.0f / scan_.qD_m;
  const BitImage img(const_cast<std::uint64_t*>(mask_words_.data()) + mk.word0, mk.width, mk.height);
  // Most of its points on the root's plane, and a few of them on (or next to) its mask.
  const auto need = static_cast<std::uint32_t>(std::ceil(static_cast<double>(params_.merge_overlap) * n));
  const std::uint32_t need_touch = std::min(n, kMergeTouchPoints);
  std::uint32_t in = 0, touch = 0, seen = 0;
  for (std::uint32_t m = cand; m != kNone; m = next_member_[m]) {
    for (std::uint32_t k = offsets_[m]; k < offsets_[m + 1]; ++k) {
      const Eigen::Vector3f p = cloud_.point(point_idx_[k]);
      ++seen;
      if (std::fabs(fr.normal.dot(p.cast<double>() - fr.centroid)) <= slab) {
        ++in;
        if (touch < need_touch) {
          const Eigen::Vector3f q = rotate_t(r, p);
          const std::int64_t cx = static_cast<std::int64_t>(std::floor(q.x() * inv_q)) - mk.gx;
          const std::int64_t cy = static_cast<std::int64_t>(std::floor(q.y() * inv_q)) - mk.gy;
          if (cx >= 0 && cy >= 0 && cx < mk.width && cy < mk.height &&
              img.get(static_cast<std::uint32_t>(cx), static_cast<std::uint32_t>(cy))) {
            ++touch;
          }
        }
      }
      if (in >= need && touch >= need_touch) return true;
      if (in + (n - seen) < need) return false;
    }
  }
  return in >= need && touch >= need_touch;
}

void Decomposer::make_outline(const BitImage& img, const Raster& ras, const Eigen::Matrix3f& r,
                              const Fit& fit, DecomposedPlane& out) {
  // Leftmost and rightmost set pixel per row, then the extreme pixel corners per grid line.
  const std::uint32_t h = img.height();
  constexpr std::int32_t kEmpty = std::numeric_limits<std::int32_t>::max();
  auto row_extent = [&](std::uint32_t y, std::int32_t& lo, std::int32_t& hi) {
    lo = kEmpty;
    hi = -1;
    const std::uint64_t* row = img.row(y);
    for (std::uint32_t w = 0; w < img.stride(); ++w) {
      if (row[w] == 0) continue;
      const auto first = static_cast<std::int32_t>(w * 64u + static_cast<std::uint32_t>(__builtin_ctzll(row[w])));
      lo = std::min(lo, first);
      break;
    }
    for (std::uint32_t w = img.stride(); w-- > 0;) {
      if (row[w] == 0) continue;
      hi = static_cast<std::int32_t>(w * 64u + 63u - static_cast<std::uint32_t>(__builtin_clzll(row[w])));
      break;
    }
  };
  std::uint32_t np = 0;
  std::int32_t prev_lo = kEmpty, prev_hi = -1;
  for (std::uint32_t j = 0; j <= h; ++j) {
    std::int32_t lo = kEmpty, hi = -1;
    if (j < h) row_extent(j, lo, hi);
    const std::int32_t l = std::min(lo, prev_lo), rr = std::max(hi, prev_hi);
    if (rr >= 0) {  // sorted by (y, x): left corner, then right corner
      line_x_[np] = l;
      line_y_[np++] = static_cast<std::int32_t>(j);
      line_x_[np] = rr + 1;
      line_y_[np++] = static_cast<std::int32_t>(j);
    }
    prev_lo = lo;
    prev_hi = hi;
  }
  out.outline_count = 0;
  if (np < 3) return;
  // Andrew's monotone chain with y as the primary coordinate (a reflection of the usual one,
  // so the chain comes out clockwise in x-y; it is reversed below).
  auto cross = [&](std::uint32_t o, std::uint32_t a, std::int32_t bx, std::int32_t by) {
    const std::int64_t oy = hull_y_[o], ox = hull_x_[o];
    return (static_cast<std::int64_t>(hull_y_[a]) - oy) * (bx - ox) -
           (static_cast<std::int64_t>(hull_x_[a]) - ox) * (by - oy);
  };
  std::uint32_t k = 0;
  for (std::uint32_t i = 0; i < np; ++i) {
    while (k >= 2 && cross(k - 2, k - 1, line_x_[i], line_y_[i]) <= 0) --k;
    hull_x_[k] = line_x_[i];
    hull_y_[k++] = line_y_[i];
  }
  for (std::uint32_t i = np - 1, t = k + 1; i-- > 0;) {
    while (k >= t && cross(k - 2, k - 1, line_x_[i], line_y_[i]) <= 0) --k;
    hull_x_[k] = line_x_[i];
    hull_y_[k++] = line_y_[i];
  }
  const std::uint32_t nv = k - 1;  // the last repeats the first
  const std::uint32_t keep = std::min(nv, kMaxOutlinePoints);
  const double qd = static_cast<double>(scan_.qD_m);
  const Eigen::Vector3d nrm = (r.cast<double>().transpose() * fit.normal);
  const Eigen::Vector3d c = (r.cast<double>().transpose() * fit.centroid);
  for (std::uint32_t m = 0; m < keep; ++m) {
    // Evenly thinned, walked backwards: counter-clockwise in x'-y', seen from +z' (the normal).
    const std::uint32_t idx = nv - 1 - static_cast<std::uint32_t>((static_cast<std::uint64_t>(m) * nv) / keep);
    const double x = static_cast<double>(ras.gx + hull_x_[idx]) * qd;
    const double y = static_cast<double>(ras.gy + hull_y_[idx]) * qd;
    double z = c.z();
    if (std::fabs(nrm.z()) > 0.3) z = c.z() - (nrm.x() * (x - c.x()) + nrm.y() * (y - c.y())) / nrm.z();
    out.outline_m[m] = (r.cast<double>() * Eigen::Vector3d(x, y, z)).cast<float>();
  }
  out.outline_count = static_cast<std::uint16_t>(keep);
}

double Decomposer::corrected_area(std::uint64_t pixels, std::uint64_t edges, std::uint32_t points,
                                  double& spacing) const {
  // As the core computes it: the raster less the half-pixel overshoot along the boundary, with
  // the sample spacing given or estimated from the density (core/src/level/stats.cpp, finish_plane).
  const double qd = static_cast<double>(scan_.qD_m);
  const double raster = static_cast<double>(pixels) * qd * qd;
  const double perim = static_cast<double>(edges) * qd;
  double area = raster;
  double s = static_cast<double>(scan_.spacing_m);
  if (s <= 0) {
    for (int it = 0; it < 3; ++it) {
      s = std::sqrt(std::max(area, 0.0) / std::max<std::uint32_t>(points, 1));
      area = raster - 0.5 * (qd - s) * perim;
    }
  }
  spacing = s;
  return std::max(raster - 0.5 * (qd - s) * perim, 0.0);
}

Status Decomposer::make_plane(std::uint32_t root, DecomposedPlane& out) {
  // Its frame: of the orientations it was found at (its members), the one whose scan direction
  // is closest to its fitted normal (ties: the earlier candidate).
  const Orientation ori0 = grid_.at(pool_[order_[root]].orientation);
  Fit fit = fit_points(root, decompose_rotation(ori0.h_deg, ori0.v_deg).col(2));
  std::uint32_t frame = root;
  double best_cos = -1;
  std::uint16_t members = 0;
  for (std::uint32_t m = root; m != kNone; m = next_member_[m]) {
    ++members;
    const Orientation om = grid_.at(pool_[order_[m]].orientation);
    const double c = std::fabs(decompose_rotation(om.h_deg, om.v_deg).col(2).cast<double>().dot(fit.normal));
    if (c > best_cos || (c == best_cos && m < frame)) {
      best_cos = c;
      frame = m;
    }
  }
  const Candidate& rc = pool_[order_[frame]];
  const Orientation ori = grid_.at(rc.orientation);
  const Eigen::Matrix3f r = decompose_rotation(ori.h_deg, ori.v_deg);
  if (fit.normal.dot(r.col(2).cast<double>()) < 0) fit.normal = -fit.normal;
  out = DecomposedPlane{};
  out.h_deg = ori.h_deg;
  out.v_deg = ori.v_deg;
  out.orientation = rc.orientation;
  out.scan_plane = rc.plane;
  out.rotation = r;
  out.candidates = members;
  out.normal = fit.normal.cast<float>();
  out.centroid_m = fit.centroid.cast<float>();
  out.rms_m = static_cast<float>(fit.rms);

  // Statistics in the frame it was found in (Table 1).
  std::uint32_t n = 0;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Vector3f bmin = Eigen::Vector3f::Constant(std::numeric_limits<float>::infinity());
  Eigen::Vector3f bmax = -bmin;
  for_each_root_point(root, [&](std::uint32_t i) {
    const Eigen::Vector3f q = rotate_t(r, cloud_.point(i));
    sum += q.cast<double>();
    bmin = bmin.cwiseMin(q);
    bmax = bmax.cwiseMax(q);
    ++n;
  });
  if (n == 0) return Status::kNotFound;
  const Eigen::Vector3d mean = sum / n;
  Eigen::Vector3d sq = Eigen::Vector3d::Zero();
  for_each_root_point(root, [&](std::uint32_t i) {
    const Eigen::Vector3d d = rotate_t(r, cloud_.point(i)).cast<double>() - mean;
    sq += d.cwiseProduct(d);
  });
  const Eigen::Vector3d var = sq / n;

  // Area: the core's boundary-corrected raster area, averaged over kAreaPhases^2 phases of the
  // pixel grid. One raster's area swings by up to a pixel row along each side with the grid's
  // phase, and Eq. 10 picks the orientation whose phase happened to give the most; the mean
  // over phases takes that luck out. The last raster, at phase 0, is the plane's image.
  const double qd = static_cast<double>(scan_.qD_m);
  Raster ras;
  std::uint64_t pixels = 0, edges = 0;
  std::uint32_t pminx = 0, pminy = 0, pmaxx = 0, pmaxy = 0;
  double area_sum = 0, spacing_sum = 0;
  for (int ph = kAreaPhases * kAreaPhases - 1; ph >= 0; --ph) {
    const int col = ph % kAreaPhases, row = ph / kAreaPhases;  // phase (col, row) of kAreaPhases^2
    const float dx = static_cast<float>(col * qd / kAreaPhases);
    const float dy = static_cast<float>(row * qd / kAreaPhases);
    LEVELSCAN_TRY(raster_points(root, r, false, ras, dx, dy));
    const BitImage im(image_.data(), ras.width, ras.height);
    Labelling lab;
    LEVELSCAN_TRY(label_components(im, lent_.runs, lent_.parent, lent_.row_first_run, lent_.shapes, lab));
    pixels = edges = 0;
    pminx = ras.width;
    pminy = ras.height;
    pmaxx = pmaxy = 0;
    for (std::uint32_t c = 0; c < lab.components; ++c) {
      const ComponentShape& sh = lent_.shapes[c];
      pixels += sh.pixels;
      edges += sh.boundary_edges;
      pminx = std::min(pminx, sh.min_x);
      pminy = std::min(pminy, sh.min_y);
      pmaxx = std::max(pmaxx, sh.max_x);
      pmaxy = std::max(pmaxy, sh.max_y);
    }
    if (pixels == 0) pminx = pminy = 0;
    double spacing = 0;
    area_sum += corrected_area(pixels, edges, n, spacing);
    spacing_sum += spacing;
  }
  const BitImage img(image_.data(), ras.width, ras.height);

  // Modes: pixel columns/rows in the image, lvlS/8 bins along z' (as the core).
  const float inv_q = 1.0f / scan_.qD_m;
  const double zbin = static_cast<double>(scan_.lvlS_m) / kModeBinsPerLevelStep;
  std::uint32_t* bx = mode_bins_.data();
  std::uint32_t* by = bx + ras.width;
  std::uint32_t* bz = by + ras.height;
  std::fill(bx, bz + kZModeBins, 0u);
  const double z0 = static_cast<double>(bmin.z());
  for_each_root_point(root, [&](std::uint32_t i) {
    const Eigen::Vector3f q = rotate_t(r, cloud_.point(i));
    const auto cx = static_cast<std::int64_t>(std::floor(q.x() * inv_q)) - ras.gx;
    const auto cy = static_cast<std::int64_t>(std::floor(q.y() * inv_q)) - ras.gy;
    ++bx[std::min<std::int64_t>(std::max<std::int64_t>(cx, 0), ras.width - 1)];
    ++by[std::min<std::int64_t>(std::max<std::int64_t>(cy, 0), ras.height - 1)];
    const auto cz = static_cast<std::int64_t>((static_cast<double>(q.z()) - z0) / zbin);
    ++bz[std::min<std::int64_t>(std::max<std::int64_t>(cz, 0), kZModeBins - 1)];
  });
  auto best = [](const std::uint32_t* bins, std::uint32_t len) {
    std::uint32_t b = 0;
    for (std::uint32_t i = 1; i < len; ++i) b = bins[i] > bins[b] ? i : b;
    return b;
  };

  PlaneStats& ps = out.stats;
  ps.id = 0;
  ps.level_index = rc.level_index;
  ps.axis = Axis::kZ;
  ps.level_m = rc.level_m;
  ps.mean_m = mean.cast<float>();
  ps.var_m2 = var.cast<float>();
  ps.std_m = var.cwiseMax(0.0).cwiseSqrt().cast<float>();
  ps.mode_m = Eigen::Vector3f(static_cast<float>((static_cast<double>(ras.gx) + best(bx, ras.width) + 0.5) * qd),
                              static_cast<float>((static_cast<double>(ras.gy) + best(by, ras.height) + 0.5) * qd),
                              static_cast<float>(z0 + (best(bz, kZModeBins) + 0.5) * zbin));
  ps.bbox_min_m = bmin;
  ps.bbox_max_m = bmax;
  ps.origin_m = Eigen::Vector2f(static_cast<float>(static_cast<double>(ras.gx) * qd),
                                static_cast<float>(static_cast<double>(ras.gy) * qd));
  ps.points = n;
  ps.pixels = static_cast<std::uint32_t>(pixels);
  ps.px_min_u = static_cast<std::uint16_t>(pminx);
  ps.px_min_v = static_cast<std::uint16_t>(pminy);
  ps.px_max_u = static_cast<std::uint16_t>(pmaxx);
  ps.px_max_v = static_cast<std::uint16_t>(pmaxy);
  ps.image_width = static_cast<std::uint16_t>(ras.width);
  ps.image_height = static_cast<std::uint16_t>(ras.height);
  ps.raster_area_m2 = static_cast<float>(static_cast<double>(pixels) * qd * qd);
  ps.perimeter_m = static_cast<float>(static_cast<double>(edges) * qd);
  ps.spacing_m = static_cast<float>(spacing_sum / (kAreaPhases * kAreaPhases));
  ps.area_m2 = static_cast<float>(area_sum / (kAreaPhases * kAreaPhases));

  make_outline(img, ras, r, fit, out);
  // Normals face the origin of the input frame (the sensor), as point-cloud tools expect; a
  // plane through the origin keeps the scan direction. The outline then turns with it.
  const double side = fit.normal.dot(fit.centroid);
  if (side > 1e-9) {
    out.normal = -out.normal;
    std::reverse(out.outline_m, out.outline_m + out.outline_count);
  }
  return Status::kOk;
}

Status Decomposer::finish() {
  if (!begun_ || finished_) return Status::kInvalidArgument;
  const std::uint32_t nc = caps_.max_candidates;
  // 1. The candidates that own points, in Eq. 10 order (largest area first).
  ncand_ = 0;
  for (std::uint32_t s = 0; s < nc; ++s) {
    if (owners_[s] > 0) order_[ncand_++] = s;
  }
  std::sort(order_.begin(), order_.begin() + ncand_, [&](std::uint32_t a, std::uint32_t b) {
    const Candidate& ca = pool_[a];
    return better(ca.area_m2, ca.orientation, ca.plane, pool_[b]);
  });
  summary_.candidates_kept = ncand_;
  for (std::uint32_t k = 0; k < ncand_; ++k) map_[order_[k]] = k;  // slot -> position

  // 2. Their points, by position, each in increasing input index.
  std::fill(offsets_.begin(), offsets_.begin() + ncand_ + 1, 0u);
  for (std::uint32_t i = 0; i < npoints_; ++i) {
    if (best_slot_[i] != kNone) ++offsets_[map_[best_slot_[i]] + 1];
  }
  for (std::uint32_t k = 0; k < ncand_; ++k) offsets_[k + 1] += offsets_[k];
  for (std::uint32_t k = 0; k < ncand_; ++k) root_of_[k] = offsets_[k];  // fill cursors
  for (std::uint32_t i = 0; i < npoints_; ++i) {
    if (best_slot_[i] != kNone) point_idx_[root_of_[map_[best_slot_[i]]]++] = i;
  }

  // 3. Merging, in passes until nothing changes. The roots are taken by the points they own
  // (most first; ties in Eq. 10 order): each joins the first root before it whose plane it lies
  // on and whose mask it touches. A candidate with a large area in its own scan may own only a
  // few points after Eq. 10 (a strip joining two surfaces at an oblique orientation), so the
  // points owned, not the scan area, say which absorbs which. Fits and masks are rebuilt from
  // all the points of each root at the start of a pass.
  for (std::uint32_t k = 0; k < ncand_; ++k) {
    next_member_[k] = kNone;
    root_of_[k] = k;
    members_[k] = k;  // the roots, in Eq. 10 order
  }
  std::uint32_t nroots = ncand_;
  for (int pass = 0; pass < kMaxMergePasses; ++pass) {
    for (std::uint32_t j = 0; j < nroots; ++j) {
      const std::uint32_t r = members_[j];
      std::uint32_t pts = 0;
      for (std::uint32_t m = r; m != kNone; m = next_member_[m]) pts += offsets_[m + 1] - offsets_[m];
      map_[r] = pts;  // map_ is free again: points per root
    }
    std::sort(members_.begin(), members_.begin() + nroots, [&](std::uint32_t a, std::uint32_t b) {
      return map_[a] != map_[b] ? map_[a] > map_[b] : a < b;
    });
    build_roots(nroots);
    std::uint32_t kept = 0;
    bool changed = false;
    for (std::uint32_t j = 0; j < nroots; ++j) {
      const std::uint32_t c = members_[j];
      bool merged = false;
      for (std::uint32_t i = 0; i < kept && !merged; ++i) {
        const std::uint32_t r = members_[i];
        if (!on_plane(c, r)) continue;
        std::uint32_t tail = c;
        for (std::uint32_t m = c; m != kNone; m = next_member_[m]) {
          root_of_[m] = r;
          tail = m;
        }
        next_member_[tail] = next_member_[r];
        next_member_[r] = c;
        merged = true;
      }
      if (merged) {
        changed = true;
        ++summary_.candidates_merged;
      } else {
        members_[kept++] = c;
      }
    }
    nroots = kept;
    if (!changed) break;
  }

  // 4. Final planes: statistics recomputed from all their points, in the frame they were found.
  std::uint32_t nstage = 0;
  for (std::uint32_t j = 0; j < nroots; ++j) {
    const std::uint32_t r = members_[j];
    std::uint32_t pts = 0;
    for_each_root_point(r, [&](std::uint32_t) { ++pts; });
    if (pts < scan_.min_points) {
      ++summary_.planes_small;
      continue;
    }
    if (nstage >= caps_.max_planes) {
      ++summary_.planes_dropped;
      continue;
    }
    DecomposedPlane& dp = staging_[nstage];
    const Status s = make_plane(r, dp);
    if (s != Status::kOk) {
      ++summary_.planes_dropped;
      continue;
    }
    if (dp.stats.area_m2 < scan_.min_area_m2) {
      ++summary_.planes_small;
      continue;
    }
    staging_root_[nstage++] = r;
  }
  // Numbered by decreasing area (ties: the earlier candidate).
  for (std::uint32_t k = 0; k < nstage; ++k) map_[k] = k;
  std::sort(map_.begin(), map_.begin() + nstage, [&](std::uint32_t a, std::uint32_t b) {
    const float aa = staging_[a].stats.area_m2, ab = staging_[b].stats.area_m2;
    if (aa != ab) return aa > ab;
    return staging_root_[a] < staging_root_[b];
  });
  std::uint32_t in_planes = 0;
  for (std::uint32_t k = 0; k < nstage; ++k) {
    planes_[k] = staging_[map_[k]];
    planes_[k].number = static_cast<std::uint16_t>(k + 1);
    planes_[k].stats.id = static_cast<std::uint16_t>(k);
    plane_root_[k] = staging_root_[map_[k]];
    for_each_root_point(plane_root_[k], [&](std::uint32_t i) {
      labels_[i] = static_cast<std::int16_t>(k);
      ++in_planes;
    });
  }
  summary_.planes = nstage;
  summary_.points_in_planes = in_planes;
  finished_ = true;
  if (summary_.status == Status::kOk &&
      (summary_.points_over_capacity > 0 || summary_.scans_exhausted > 0 ||
       summary_.candidates_dropped > 0 || summary_.planes_dropped > 0)) {
    summary_.status = Status::kResourceExhausted;
  }
  return summary_.status;
}

Status Decomposer::run(const CloudView& cloud, const DecomposeParams& params) {
  LEVELSCAN_TRY(begin(cloud, params));
  const Status s = scan_orientations(0, orientation_count());
  if (s != Status::kOk) return s;
  return finish();
}

Status Decomposer::render_plane(std::uint16_t index, Span<std::uint64_t> words, BitImage& out) {
  if (!finished_ || index >= summary_.planes) return Status::kNotFound;
  const DecomposedPlane& dp = planes_[index];
  const std::uint32_t w = dp.stats.image_width, h = dp.stats.image_height;
  if (words.size() < BitImage::words_for(w, h)) return Status::kResourceExhausted;
  Raster ras;
  LEVELSCAN_TRY(raster_points(plane_root_[index], dp.rotation, false, ras));
  if (ras.width != w || ras.height != h) return Status::kDataLoss;
  out = BitImage(words.data(), w, h);
  const BitImage src(image_.data(), w, h);
  for (std::uint32_t y = 0; y < h; ++y) std::memcpy(out.row(y), src.row(y), out.stride() * sizeof(std::uint64_t));
  return Status::kOk;
}

std::uint32_t Decomposer::plane_points(std::uint16_t index, Span<std::uint32_t> out) const {
  if (!finished_ || index >= summary_.planes) return 0;
  std::uint32_t n = 0;
  for_each_root_point(plane_root_[index], [&](std::uint32_t i) {
    if (n < out.size()) out[n] = i;
    ++n;
  });
  return n;
}

}  // namespace levelscan
