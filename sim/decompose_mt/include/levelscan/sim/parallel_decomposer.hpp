#pragma once
/// The decomposition (levelscan/core/decompose.hpp) on several threads of the host.
///
///   sim::ParallelDecomposer pd(caps, 2);             // one core workspace per thread, here
///   Status s = pd.run(cloud, params);               // orientations dealt out, merged
///   for (const DecomposedPlane& p : pd.result().planes()) ...
///
/// Thread t scans orientations t, t + T, t + 2T, ... (the costs of neighbouring orientations
/// are alike, so this balances), then the first workspace absorbs the others in thread order and
/// finishes. The result is identical for any thread count (see Decomposer). Starting the
/// threads allocates (std::thread); the scans themselves do not.
#include <cstdint>
#include <memory>
#include <vector>

#include "levelscan/core/decompose.hpp"

namespace levelscan::sim {

class ParallelDecomposer {
 public:
  /// `threads` workspaces sized from `caps` (at least one; 0 means one).
  ParallelDecomposer(const DecomposeCapacities& caps, unsigned threads);

  /// False when the capacities were invalid (every run then gives kInvalidArgument).
  bool ok() const;
  unsigned threads() const { return static_cast<unsigned>(workers_.size()); }
  std::size_t workspace_bytes() const;

  /// Decomposes `cloud`: the first error of any thread, in thread order, or the merged status.
  Status run(const CloudView& cloud, const DecomposeParams& params);

  /// The merged decomposition of the last run: planes, labels, summary.
  const Decomposer& result() const { return *workers_.front(); }
  Decomposer& result() { return *workers_.front(); }

 private:
  std::vector<std::unique_ptr<Decomposer>> workers_;
};

}  // namespace levelscan::sim
