#pragma once
/// Zero-copy, read-only view of the caller's points: three float channels with a common stride.
/// Covers interleaved xyz arrays, arrays of Eigen::Vector3f, and N x 3 / 3 x N Eigen matrices.
#include <cstddef>
#include <cstdint>

#include <Eigen/Core>

namespace levelscan {

enum class Axis : std::uint8_t { kX = 0, kY = 1, kZ = 2 };

constexpr const char* to_string(Axis a) { return a == Axis::kX ? "x" : a == Axis::kY ? "y" : "z"; }

class CloudView {
 public:
  constexpr CloudView() = default;
  /// Channels at x[i * stride], y[i * stride], z[i * stride] (stride counted in floats).
  constexpr CloudView(const float* x, const float* y, const float* z, std::size_t count,
                      std::size_t stride)
      : x_(x), y_(y), z_(z), count_(count), stride_(stride) {}

  /// Interleaved x y z x y z ... (count points, 3 * count floats).
  /// A null xyz (an empty std::vector's data()) gives an empty view: nullptr + 1 would be UB.
  static constexpr CloudView interleaved(const float* xyz, std::size_t count) {
    return xyz == nullptr ? CloudView() : CloudView(xyz, xyz + 1, xyz + 2, count, 3);
  }
  /// An array of Eigen::Vector3f (contiguous, no padding for this fixed size).
  static CloudView from_vectors(const Eigen::Vector3f* points, std::size_t count) {
    static_assert(sizeof(Eigen::Vector3f) == 3 * sizeof(float), "Vector3f must be packed");
    return interleaved(points->data(), count);
  }
  /// A 3 x N column-major matrix (each column a point).
  static CloudView from_matrix(const Eigen::Matrix3Xf& m) {
    return interleaved(m.data(), static_cast<std::size_t>(m.cols()));
  }
  /// An N x 3 column-major matrix (each row a point).
  static CloudView from_matrix(const Eigen::MatrixX3f& m) {
    const auto n = static_cast<std::size_t>(m.rows());
    return CloudView(m.data(), m.data() + n, m.data() + 2 * n, n, 1);
  }

  constexpr std::size_t size() const { return count_; }
  constexpr bool empty() const { return count_ == 0; }
  float x(std::size_t i) const { return x_[i * stride_]; }
  float y(std::size_t i) const { return y_[i * stride_]; }
  float z(std::size_t i) const { return z_[i * stride_]; }
  float coord(std::size_t i, Axis a) const {
    return a == Axis::kX ? x(i) : a == Axis::kY ? y(i) : z(i);
  }
  /// Base pointer of one coordinate channel; element i is at channel(a)[i * stride()].
  const float* channel(Axis a) const { return a == Axis::kX ? x_ : a == Axis::kY ? y_ : z_; }
  constexpr std::size_t stride() const { return stride_; }
  Eigen::Vector3f point(std::size_t i) const { return {x(i), y(i), z(i)}; }
  /// A view of points [first, first + count) of this one.
  CloudView slice(std::size_t first, std::size_t count) const {
    return CloudView(x_ + first * stride_, y_ + first * stride_, z_ + first * stride_, count,
                     stride_);
  }

 private:
  const float* x_ = nullptr;
  const float* y_ = nullptr;
  const float* z_ = nullptr;
  std::size_t count_ = 0;
  std::size_t stride_ = 3;
};

}  // namespace levelscan
