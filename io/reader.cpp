#include <evdenoise/reader.hpp>

#include <limits>

#include "io/detail/byte_source.hpp"
#include "io/detail/formats.hpp"
#include "io/detail/hdf5_component.hpp"
#include "io/detail/reader_base.hpp"

namespace evd {

EventReader::EventReader(std::string path, Format format, const ReaderOptions& options)
    : path_(std::move(path)), format_(format), options_(options) {}

bool EventReader::read(EventChunk& out, std::size_t max_events) {
  out.clear();
  if (pending_error_) {
    auto error = std::move(pending_error_);
    finished_ = true;
    throw *error;
  }
  if (max_events == 0) max_events = 1;
  while (!finished_ && out.size() < max_events) {
    try {
      decode(out, max_events - out.size());
    } catch (const FormatError& e) {
      finished_ = true;
      if (out.empty()) throw;
      pending_error_ = std::make_unique<FormatError>(e);
      return true;
    }
    if (live_ && !out.empty()) break;  // what has arrived goes on now
  }
  if (has_labels_ && out.labels.size() != out.events.size()) out.labels.resize(out.events.size(), kReal);
  return !out.empty() || !finished_;
}

namespace detail {

void ReaderBase::settle_geometry(Geometry from_file, const std::string& where_looked) {
  if (from_file.known()) {
    geometry_ = from_file;
  } else if (options_.geometry.known()) {
    geometry_ = options_.geometry;
  } else if (options_.geometry_optional) {
    geometry_ = {std::numeric_limits<std::int16_t>::max(), std::numeric_limits<std::int16_t>::max()};
    geometry_given_ = false;
  } else {
    throw FormatError(path_, 0,
                      "sensor geometry unknown: " + where_looked + " give none; pass it (e.g. --geometry 346x260)");
  }
}

bool ReaderBase::handle_backwards(std::int64_t& t) {
  std::int64_t step = 0;
  if (__builtin_sub_overflow(last_t_, t, &step)) step = std::numeric_limits<std::int64_t>::max();
  ++stats_.backwards_steps;
  if (step > stats_.largest_backwards_step_us) stats_.largest_backwards_step_us = step;
  switch (options_.backwards) {
    case BackwardsPolicy::clamp:
      t = last_t_;
      return true;
    case BackwardsPolicy::drop:
      ++stats_.dropped_backwards;
      return false;
    case BackwardsPolicy::fail:
      break;
  }
  throw FormatError(path_, stats_.events,
                    "timestamp " + std::to_string(t) + " us steps back " + std::to_string(step) +
                        " us from its predecessor",
                    "event index");
}

}  // namespace detail

std::unique_ptr<EventReader> open_reader(const std::string& path, const ReaderOptions& options) {
  Format format = options.format;
  const Endpoint endpoint = endpoint_of(path);
  if (endpoint == Endpoint::tcp_connect) {
    if (format != Format::unknown && format != Format::aedat4)
      throw FormatError(path, 0, "the network stream is AEDAT 4.0 packets; --format " + std::string(format_name(format)) +
                                     " cannot be read from it");
    return detail::make_aedat4_reader(path, options);
  }
  if (endpoint == Endpoint::standard_stream && format == Format::unknown)
    throw FormatError(path, 0, "standard input is not probed for its format; name it (e.g. --format aedat4)");
  if (endpoint == Endpoint::standard_stream && (format == Format::hdf5 || format == Format::mat))
    throw FormatError(path, 0, std::string(format_name(format)) + " files need seeking and cannot be read from a pipe");
  if (format == Format::unknown) format = detect_format(path);
  switch (format) {
    case Format::text:
    case Format::csv: return detail::make_text_reader(path, format, options);
    case Format::aedat2: return detail::make_aedat2_reader(path, options);
    case Format::aedat3: return detail::make_aedat3_reader(path, options);
    case Format::aedat4: return detail::make_aedat4_reader(path, options);
    case Format::evt2:
    case Format::evt3: return detail::make_raw_reader(path, format, options);
    case Format::dat: return detail::make_dat_reader(path, options);
    case Format::hdf5: return detail::hdf5_component(path).hdf5_reader(path, options);
    case Format::mat: return detail::hdf5_component(path).mat_reader(path, options);
    case Format::libcaer: return detail::make_libcaer_reader(path, options);
    case Format::unknown: break;
  }
  // Opening it first gives "cannot open" for missing files rather than "unknown format".
  detail::ByteSource probe(path, 4096);
  throw FormatError(path, 0,
                    "format not recognised from content or extension; name it (e.g. --format libcaer)");
}

EventChunk read_all(const std::string& path, const ReaderOptions& options) {
  auto reader = open_reader(path, options);
  EventChunk all, chunk;
  while (reader->read(chunk)) all.append(chunk);
  if (reader->has_labels() && all.labels.size() != all.events.size()) all.labels.resize(all.events.size(), kReal);
  return all;
}

}  // namespace evd
