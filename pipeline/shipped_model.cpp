#include <dlfcn.h>

#include <filesystem>
#include <string>
#include <vector>

#include <evdenoise/denoiser.hpp>

namespace evd {

namespace {
// The file this function's code was loaded from: the program, libevdenoise.so, or a Python
// extension module, whichever holds the library.
std::filesystem::path this_binary() {
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&this_binary), &info) == 0 || info.dli_fname == nullptr) return {};
  std::error_code error;
  const auto path = std::filesystem::canonical(info.dli_fname, error);
  return error ? std::filesystem::path() : path;
}
}  // namespace

std::string shipped_model_path() {
  namespace fs = std::filesystem;
  constexpr const char* kInstalled = "share/evdenoise/models/default.safetensors";
  std::vector<fs::path> candidates;
  // PREFIX/bin/evdenoise, PREFIX/lib/libevdenoise.so, PREFIX/lib/python3/dist-packages/evdenoise/x.so:
  // the prefix is one to four folders up.
  fs::path dir = this_binary().parent_path();
  for (int up = 0; up < 4 && !dir.empty() && dir != dir.root_path(); ++up) {
    dir = dir.parent_path();
    candidates.push_back(dir / kInstalled);
  }
  candidates.push_back(fs::path(EVD_SOURCE_DIR) / "data/models/default.safetensors");
  std::string looked;
  for (const fs::path& p : candidates) {
    std::error_code error;
    if (fs::is_regular_file(p, error)) return p.string();
    looked += (looked.empty() ? "" : ", ") + p.string();
  }
  throw ModelError("the shipped model is in none of: " + looked);
}

}  // namespace evd
