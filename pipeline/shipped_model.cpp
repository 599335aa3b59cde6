#include <filesystem>
#include <string>
#include <vector>

#include <evdenoise/denoiser.hpp>

#include "io/detail/install_location.hpp"

namespace evd {

std::string shipped_model_path() {
  namespace fs = std::filesystem;
  constexpr const char* kInstalled = "share/evdenoise/models/default.safetensors";
  std::vector<fs::path> candidates = detail::under_prefixes_of_this_binary(kInstalled);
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
