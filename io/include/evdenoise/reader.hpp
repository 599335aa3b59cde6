// Streaming readers for every supported event file format.
//
// Promises:
// - Constant memory: a reader holds one buffer (about `buffer_bytes`), whatever the file size.
// - Time comes out as int64 µs, counter wraps unwrapped. A real backwards step is never hidden:
//   it is counted in ReadStats and handled by ReaderOptions::backwards (default: clamp to the
//   previous timestamp, so the stream stays monotonic).
// - Events outside the sensor geometry are counted (ReadStats::out_of_geometry) and not passed on.
// - Records a format defines but that are not polarity events (APS samples, IMU, triggers,
//   monitoring words) are counted per kind in ReadStats::skipped.
// - Bad input raises FormatError naming the file, the byte offset and the fault, but only after
//   every event decoded before the fault has been delivered: read() first returns those events,
//   then the next read() throws.
// - Live sources ("-" for standard input, "tcp://HOST:PORT" for a DV network server; see
//   Endpoint in format.hpp): read() returns the events that have arrived rather than waiting for
//   a full chunk, and the stream ends cleanly when the sender closes it.
#pragma once

#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <evdenoise/error.hpp>
#include <evdenoise/event.hpp>
#include <evdenoise/format.hpp>

namespace evd {

enum class TimeUnit { automatic, seconds, microseconds };
enum class Bit10Meaning { special, noise_label };  // AEDAT 2.0 DAVIS address bit 10
enum class BackwardsPolicy { clamp, drop, fail };

struct ReaderOptions {
  Format format = Format::unknown;  // unknown: detect by content, then by extension
  Geometry geometry;                // used when the file does not give one
  TimeUnit time_unit = TimeUnit::automatic;       // text and .mat files
  Bit10Meaning bit10 = Bit10Meaning::special;     // AEDAT 2.0
  int mat_index_base = 0;           // 1: subtract 1 from stored coordinates (MATLAB style)
  std::string aedat4_stream;        // stream id or originalOutputName; empty: first EVTS stream
  BackwardsPolicy backwards = BackwardsPolicy::clamp;
  std::size_t buffer_bytes = std::size_t{1} << 20;
  // For describing a file: one that gives no geometry, with none passed, opens anyway;
  // geometry_given() is then false and geometry() the widest the coordinates can take (32767 x
  // 32767), so that every event is passed on and its x and y ranges can be observed.
  bool geometry_optional = false;
  // When set (e.g. by a SIGINT handler), a read waiting on a pipe or socket gives up within
  // 0.1 s and the stream ends there, cleanly.
  const std::atomic<bool>* stop = nullptr;
  // tcp:// only: when the server closes the stream or it breaks off, connect again (after 0.1 s,
  // doubling to 5 s) until it answers or `stop` is set; the events go on as one stream.
  bool reconnect = false;
};

// One stream of a multi-stream file (AEDAT 4.0, AEDAT 3.1 sources).
struct StreamDescription {
  int id = 0;
  std::string type;  // "EVTS", "FRME", "IMUS", "TRIG", ...
  std::string name;  // originalOutputName, or the source name
  Geometry geometry;
  std::string source;  // camera name
};

struct ReadStats {
  std::uint64_t events = 0;           // delivered
  std::uint64_t out_of_geometry = 0;  // decoded, outside the geometry, not delivered
  std::uint64_t backwards_steps = 0;  // events whose time was below their predecessor's
  std::int64_t largest_backwards_step_us = 0;
  std::uint64_t dropped_backwards = 0;  // with BackwardsPolicy::drop
  std::uint64_t wraps = 0;              // timestamp counter wraps unwrapped
  std::map<std::string, std::uint64_t> skipped;  // records of other kinds, by kind
};

class EventReader {
 public:
  virtual ~EventReader() = default;

  // Replaces `out` with the next events: `max_events` of them, give or take the few more that
  // one record can hold (an EVT 3.0 vector word), fewer at the end. Returns false at end of stream.
  // Throws FormatError on bad input, after the events before the fault were returned.
  bool read(EventChunk& out, std::size_t max_events = 65536);

  Format format() const { return format_; }
  const std::string& path() const { return path_; }
  Geometry geometry() const { return geometry_; }
  // False when neither the file nor the options gave a geometry (ReaderOptions::geometry_optional).
  bool geometry_given() const { return geometry_given_; }
  bool has_labels() const { return has_labels_; }
  // A pipe or socket: no size, no seeking, events as they arrive.
  bool live() const { return live_; }
  const ReadStats& stats() const { return stats_; }
  const std::vector<StreamDescription>& streams() const { return streams_; }
  std::uint64_t file_size() const { return file_size_; }
  // Bytes consumed so far; for progress reporting.
  virtual std::uint64_t bytes_read() const = 0;

 protected:
  EventReader(std::string path, Format format, const ReaderOptions& options);
  // Appends up to `max_events` events to `out`; sets `finished_` at end of stream; throws
  // FormatError on bad input (events already appended are still delivered).
  virtual void decode(EventChunk& out, std::size_t max_events) = 0;

  std::string path_;
  Format format_;
  ReaderOptions options_;
  Geometry geometry_;
  bool geometry_given_ = true;
  bool has_labels_ = false;
  ReadStats stats_;
  std::vector<StreamDescription> streams_;
  std::uint64_t file_size_ = 0;
  bool finished_ = false;
  bool live_ = false;

 private:
  std::unique_ptr<FormatError> pending_error_;
};

// Opens `path` for streaming; the format comes from `options.format`, else the content, else the
// extension. Throws FormatError when the file cannot be opened or its header is bad, and when no
// geometry is known (neither the file nor `options.geometry` gives one) unless
// `options.geometry_optional`.
std::unique_ptr<EventReader> open_reader(const std::string& path, const ReaderOptions& options = {});

// Reads a whole stream into memory: for tests and small files only.
EventChunk read_all(const std::string& path, const ReaderOptions& options = {});

}  // namespace evd
