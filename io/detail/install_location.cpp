#include "io/detail/install_location.hpp"

#include <dlfcn.h>

namespace evd::detail {
namespace {
std::filesystem::path this_binary() {
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&this_binary), &info) == 0 || info.dli_fname == nullptr) return {};
  std::error_code error;
  const auto path = std::filesystem::canonical(info.dli_fname, error);
  return error ? std::filesystem::path() : path;
}
}  // namespace

std::vector<std::filesystem::path> under_prefixes_of_this_binary(std::string_view relative) {
  std::vector<std::filesystem::path> candidates;
  std::filesystem::path dir = this_binary().parent_path();
  for (int up = 0; up < 4 && !dir.empty() && dir != dir.root_path(); ++up) {
    dir = dir.parent_path();
    candidates.push_back(dir / relative);
  }
  return candidates;
}

}  // namespace evd::detail
