#pragma once
/// File-name handling shared by the reader's format sniffing and write_points.
#include <algorithm>
#include <string>

namespace levelscan::sim::detail {

/// The extension after the last '.' of the last path component, lower-cased ASCII; "" if none.
inline std::string lower_extension(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  const std::size_t dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return {};
  std::string ext = path.substr(dot + 1);
  std::transform(ext.begin(), ext.end(), ext.begin(), [](char c) {
    return c >= 'A' && c <= 'Z' ? static_cast<char>(c - 'A' + 'a') : c;
  });
  return ext;
}

}  // namespace levelscan::sim::detail
