// Writers for the formats that can hold events: write chunks in stream order, then close().
//
// Promises: what a writer writes, the matching reader reads back identically (events, and labels
// where the format holds them). Coordinates outside the geometry, and times a format cannot
// represent, are refused with FormatError (naming the event index), never silently altered.
// Besides files: "-" writes to standard output (every format but HDF5 and MAT; AEDAT 4.0 then
// has no seek table), and "tcp-listen://HOST:PORT" serves AEDAT 4.0 as the DV network stream to
// any number of clients (docs/network-protocol.md): each gets the IOHeader, then every packet
// sent after it joined; one that falls `client_buffer_bytes` behind is dropped with a message
// and never slows the others.
#pragma once

#include <atomic>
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
  // tcp-listen:// only: the constructor waits for this many clients before it returns, so that
  // a replay loses nothing; `stop` (e.g. set by a SIGINT handler) ends the wait.
  int wait_clients = 1;
  std::size_t client_buffer_bytes = std::size_t{64} << 20;
  int max_clients = 10;
  const std::atomic<bool>* stop = nullptr;
};

class EventWriter {
 public:
  virtual ~EventWriter() = default;
  // Chunks must come in time order; labels are written when the chunk has them.
  virtual void write(const EventChunk& chunk) = 0;
  // Sends what has been written on now (a pipe, a network client) instead of when a buffer
  // fills: for live outputs, after every chunk. Files need not call it.
  virtual void flush() {}
  // Finishes the file (tables, patched headers). Must be called; a writer destroyed open leaves
  // an incomplete file.
  virtual void close() = 0;
  std::uint64_t events_written() const { return events_written_; }

 protected:
  std::uint64_t events_written_ = 0;
};

std::unique_ptr<EventWriter> open_writer(const std::string& path, const WriterOptions& options);

}  // namespace evd
