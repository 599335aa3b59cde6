#include <evdenoise/writer.hpp>

#include "io/detail/formats.hpp"
#include "io/detail/hdf5_component.hpp"

namespace evd {

std::unique_ptr<EventWriter> open_writer(const std::string& path, const WriterOptions& options) {
  Format format = options.format;
  const Endpoint endpoint = endpoint_of(path);
  if (endpoint == Endpoint::tcp_connect)
    throw FormatError(path, 0, "tcp:// is an input; serve the kept events with tcp-listen://HOST:PORT");
  if (endpoint == Endpoint::tcp_listen) {
    if (format != Format::unknown && format != Format::aedat4)
      throw FormatError(path, 0, "the network stream is AEDAT 4.0 packets; it cannot carry " + std::string(format_name(format)));
    format = Format::aedat4;
  }
  if (endpoint == Endpoint::standard_stream && format == Format::unknown)
    throw FormatError(path, 0, "standard output has no extension to name the format; name it (e.g. --to text)");
  if (endpoint == Endpoint::standard_stream && (format == Format::hdf5 || format == Format::mat))
    throw FormatError(path, 0, std::string(format_name(format)) + " files need seeking and cannot be written to a pipe");
  if (format == Format::unknown) format = detect_format_by_extension(path);
  if (!options.geometry.known()) throw FormatError(path, 0, "a writer needs the sensor geometry");
  switch (format) {
    case Format::text:
    case Format::csv: return detail::make_text_writer(path, format, options);
    case Format::aedat2: return detail::make_aedat2_writer(path, options);
    case Format::aedat4: return detail::make_aedat4_writer(path, options);
    case Format::evt2: return detail::make_evt2_writer(path, options);
    case Format::dat: return detail::make_dat_writer(path, options);
    case Format::hdf5: return detail::hdf5_component(path).hdf5_writer(path, options);
    case Format::mat: return detail::hdf5_component(path).mat_writer(path, options);
    case Format::evt3:
      // A ".raw" name means EVT 3.0 when reading headerless data, but our RAW writer is EVT 2.0.
      if (options.format == Format::unknown && path.size() >= 4 && path.compare(path.size() - 4, 4, ".raw") == 0)
        return detail::make_evt2_writer(path, options);
      [[fallthrough]];
    default: break;
  }
  throw FormatError(path, 0, "cannot write format '" + std::string(format_name(format)) +
                                 "'; writable: text, csv, aedat2, aedat4, evt2, dat, hdf5, mat");
}

}  // namespace evd
