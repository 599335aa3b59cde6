// Private: where the library's installed files are, found from the binary that holds its code
// (a program, libevdenoise.so or the Python extension), so that an installed prefix can be moved.
#pragma once

#include <filesystem>
#include <string_view>
#include <vector>

namespace evd::detail {

// `relative` under each of the one to four folders above the holding binary's, nearest first:
// PREFIX/bin/evdenoise, PREFIX/lib/libevdenoise.so and
// PREFIX/lib/python3/dist-packages/evdenoise/x.so all reach PREFIX/relative.
std::vector<std::filesystem::path> under_prefixes_of_this_binary(std::string_view relative);

}  // namespace evd::detail
