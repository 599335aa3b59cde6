#include "app/reader_flags.hpp"

namespace evd::app {

void ReaderFlags::add_to(CLI::App& c) {
  c.add_option("--format", format, "input format when content and extension do not say (aedat2, aedat3, aedat4, evt2, evt3, dat, text, csv, hdf5, mat, libcaer)");
  c.add_option("--geometry", geometry, "sensor size WxH, used when the file gives none (e.g. 346x260)");
  c.add_option("--time-unit", time_unit, "text and .mat timestamps: auto, s or us")->check(CLI::IsMember({"auto", "s", "us"}));
  c.add_option("--bit10", bit10, "AEDAT 2.0 DAVIS bit 10: special (skip) or noise-label (v2e labels)")
      ->check(CLI::IsMember({"special", "noise-label"}));
  c.add_option("--index-base", index_base, ".mat coordinates: 0 as stored, 1 to subtract 1 (MATLAB style)")->check(CLI::Range(0, 1));
  c.add_option("--stream", stream, "AEDAT 4.0 event stream: id or name (default: first EVTS stream)");
  c.add_option("--backwards", backwards, "a timestamp below its predecessor: clamp (to it), drop, or fail")
      ->check(CLI::IsMember({"clamp", "drop", "fail"}));
  c.add_flag("--reconnect", reconnect, "tcp:// input: when the server goes away, connect again with backoff (until SIGINT)");
}

ReaderOptions ReaderFlags::options() const {
  ReaderOptions o;
  if (!format.empty()) {
    const auto f = parse_format(format);
    if (!f) throw CLI::ValidationError("--format", "unknown format '" + format + "'");
    o.format = *f;
  }
  if (!geometry.empty()) {
    try {
      o.geometry = parse_geometry(geometry);
    } catch (const std::invalid_argument& e) {
      throw CLI::ValidationError("--geometry", e.what());
    }
  }
  o.time_unit = time_unit == "s" ? TimeUnit::seconds : time_unit == "us" ? TimeUnit::microseconds : TimeUnit::automatic;
  o.bit10 = bit10 == "noise-label" ? Bit10Meaning::noise_label : Bit10Meaning::special;
  o.mat_index_base = index_base;
  o.aedat4_stream = stream;
  o.reconnect = reconnect;
  o.backwards = backwards == "drop" ? BackwardsPolicy::drop : backwards == "fail" ? BackwardsPolicy::fail : BackwardsPolicy::clamp;
  return o;
}

Format parse_output_format(const std::string& name) {
  const auto f = parse_format(name);
  if (!f || !can_write(*f)) throw CLI::ValidationError("--to", "cannot write format '" + name + "'");
  return *f;
}

}  // namespace evd::app
