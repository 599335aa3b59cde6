#include "io/detail/hdf5_component.hpp"

#include <dlfcn.h>

#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <vector>

#include <evdenoise/error.hpp>

#include "io/detail/install_location.hpp"

namespace evd::detail {
namespace {

std::atomic<const Hdf5Component*> linked{nullptr};

struct Loaded {
  const Hdf5Component* component = nullptr;
  std::string looked;  // each place tried, and what was wrong there
};

Loaded load() {
  namespace fs = std::filesystem;
  const std::string relative = std::string("lib/evdenoise/") + kHdf5ComponentFile;
  std::vector<fs::path> candidates;
  if (const char* named = std::getenv("EVDENOISE_HDF5_COMPONENT")) {
    candidates.emplace_back(named);
  } else {
    candidates = under_prefixes_of_this_binary(relative);
    // A build tree, and the prefix this build installs to, when the binary is elsewhere (a program
    // linked with the static library).
    candidates.push_back(fs::path(EVD_BINARY_DIR) / relative);
    candidates.push_back(fs::path(EVD_INSTALL_PREFIX) / relative);
  }
  Loaded loaded;
  for (const fs::path& candidate : candidates) {
    std::error_code error;
    if (!fs::is_regular_file(candidate, error)) {
      loaded.looked += "\n  " + candidate.string() + " (none)";
      continue;
    }
    // Never closed: the readers' code lives in it for as long as the process.
    void* handle = ::dlopen(candidate.c_str(), RTLD_NOW | RTLD_LOCAL);
    const char* why = handle == nullptr ? ::dlerror() : nullptr;
    auto* entry = handle == nullptr ? nullptr : reinterpret_cast<const Hdf5Component* (*)()>(::dlsym(handle, kHdf5ComponentSymbol));
    if (entry != nullptr && (loaded.component = entry()) != nullptr) return loaded;
    loaded.looked += "\n  " + candidate.string() + " (" + (why != nullptr ? why : "not a component: no entry point") + ")";
  }
  return loaded;
}

}  // namespace

void use_linked_hdf5_component(const Hdf5Component& component) { linked.store(&component); }

const Hdf5Component& hdf5_component(const std::string& path) {
  if (const Hdf5Component* component = linked.load()) return *component;
  static const Loaded loaded = load();
  if (loaded.component == nullptr)
    throw FormatError(path, 0,
                      std::string("an HDF5 or MAT file: reading and writing those needs evdenoise's HDF5 component, ") + kHdf5ComponentFile +
                          " (built when Debian's libhdf5-dev and libmatio-dev are found), which is in none of:" + loaded.looked);
  return *loaded.component;
}

}  // namespace evd::detail
