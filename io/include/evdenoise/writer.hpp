// Writers for the formats that can hold events: write chunks in stream order, then close().
//
// Promises: what a writer writes, the matching reader reads back identically (events, and labels
// where the format holds them). Coordinates outside the geometry, and times a format cannot
// represent, are refused with FormatError (naming the event index), never silently altered.
#pragma once

#include <memory>
#include <string>

#include <evdenoise/error.hpp>
#include <evdenoise/event.hpp>
#include <evdenoise/format.hpp>

namespace evd {

enum class Aedat4Compression { none, lz4, lz4_high, zstd, zstd_high };

struct WriterOptions {
  Format format = Format::unknown;  // unknown: from the file name's extension
  Geometry geometry;                // required
  bool write_labels = true;         // where the format can hold them
  Aedat4Compression aedat4_compression = Aedat4Compression::lz4;
  std::string camera_name = "evdenoise";
};

class EventWriter {
 public:
  virtual ~EventWriter() = default;
  // Chunks must come in time order; labels are written when the chunk has them.
  virtual void write(const EventChunk& chunk) = 0;
  // Finishes the file (tables, patched headers). Must be called; a writer destroyed open leaves
  // an incomplete file.
  virtual void close() = 0;
  std::uint64_t events_written() const { return events_written_; }

 protected:
  std::uint64_t events_written_ = 0;
};

std::unique_ptr<EventWriter> open_writer(const std::string& path, const WriterOptions& options);

}  // namespace evd
