#pragma once
/// A minimal C++17 stand-in for std::span: pointer and length, no ownership.
#include <cstddef>

namespace levelscan {

template <typename T>
class Span {
 public:
  constexpr Span() = default;
  constexpr Span(T* data, std::size_t size) : data_(data), size_(size) {}
  template <typename Container>
  constexpr Span(Container& c) : data_(c.data()), size_(c.size()) {}  // NOLINT(google-explicit-constructor)
  constexpr T* data() const { return data_; }
  constexpr std::size_t size() const { return size_; }
  constexpr bool empty() const { return size_ == 0; }
  constexpr T& operator[](std::size_t i) const { return data_[i]; }
  constexpr T* begin() const { return data_; }
  constexpr T* end() const { return data_ + size_; }
  constexpr Span first(std::size_t n) const { return Span(data_, n < size_ ? n : size_); }

 private:
  T* data_ = nullptr;
  std::size_t size_ = 0;
};

}  // namespace levelscan
