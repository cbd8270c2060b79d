#include "levelscan/sim/parallel_decomposer.hpp"

#include <thread>

namespace levelscan::sim {

ParallelDecomposer::ParallelDecomposer(const DecomposeCapacities& caps, unsigned threads) {
  const unsigned n = threads == 0 ? 1u : threads;
  workers_.reserve(n);
  for (unsigned t = 0; t < n; ++t) workers_.push_back(std::make_unique<Decomposer>(caps));
}

bool ParallelDecomposer::ok() const { return workers_.front()->ok(); }

std::size_t ParallelDecomposer::workspace_bytes() const {
  std::size_t bytes = 0;
  for (const auto& w : workers_) bytes += w->workspace_bytes();
  return bytes;
}

Status ParallelDecomposer::run(const CloudView& cloud, const DecomposeParams& params) {
  const auto n = static_cast<std::uint32_t>(workers_.size());
  for (auto& w : workers_) LEVELSCAN_TRY(w->begin(cloud, params));
  const std::uint32_t total = workers_.front()->orientation_count();
  std::vector<Status> status(n, Status::kOk);
  auto work = [&](std::uint32_t t) {
    for (std::uint32_t o = t; o < total; o += n) {
      const Status s = workers_[t]->scan_orientations(o, 1);
      if (s != Status::kOk) {
        status[t] = s;
        return;
      }
    }
  };
  std::vector<std::thread> pool;
  pool.reserve(n - 1);
  for (std::uint32_t t = 1; t < n; ++t) pool.emplace_back(work, t);
  work(0);
  for (auto& th : pool) th.join();
  for (const Status s : status) LEVELSCAN_TRY(s);
  for (std::uint32_t t = 1; t < n; ++t) LEVELSCAN_TRY(workers_.front()->absorb(*workers_[t]));
  return workers_.front()->finish();
}

}  // namespace levelscan::sim
