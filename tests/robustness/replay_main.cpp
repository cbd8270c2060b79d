// Runs a fuzz target's LLVMFuzzerTestOneInput over files, without libFuzzer (any compiler): every
// committed seed and every past crash input (fuzz/regressions/<target>/) stays a test in the
// normal build. A broken invariant aborts, which fails the test.
// Usage: <replay> <file or directory> ...
#include <dirent.h>
#include <sys/stat.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace {

bool run_file(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) {
    std::fprintf(stderr, "%s: cannot open\n", path.c_str());
    return false;
  }
  std::vector<std::uint8_t> bytes;
  std::uint8_t buf[4096];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) bytes.insert(bytes.end(), buf, buf + n);
  std::fclose(f);
  std::fprintf(stderr, "replay %s (%zu bytes)\n", path.c_str(), bytes.size());
  static_cast<void>(LLVMFuzzerTestOneInput(bytes.data(), bytes.size()));
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  std::size_t files = 0;
  bool ok = true;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    struct stat st {};
    if (stat(arg.c_str(), &st) != 0) continue;  // a target may have no regressions yet
    if (!S_ISDIR(st.st_mode)) {
      ok = run_file(arg) && ok;
      ++files;
      continue;
    }
    DIR* d = opendir(arg.c_str());
    if (d == nullptr) continue;
    std::vector<std::string> names;
    while (const dirent* e = readdir(d)) {
      if (e->d_name[0] != '.') names.emplace_back(e->d_name);
    }
    closedir(d);
    // In name order: a finding that needs an earlier input's state (a target's static engine)
    // is committed as name-ordered steps.
    std::sort(names.begin(), names.end());
    for (const std::string& name : names) {
      ok = run_file(arg + "/" + name) && ok;
      ++files;
    }
  }
  std::fprintf(stderr, "replayed %zu inputs\n", files);
  return ok ? 0 : 1;
}
