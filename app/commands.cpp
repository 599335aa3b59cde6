#include "app/commands.hpp"

#include <evdenoise/format.hpp>

namespace evd::app {

void require_label_format(const std::string& out) {
  if (!can_write_labels(detect_format_by_extension(out)))
    throw CLI::ValidationError("OUT", "'" + out + "' is a format that cannot hold labels; use .h5, .txt, .csv, .aedat or .mat");
}

}  // namespace evd::app
