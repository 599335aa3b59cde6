// The event file formats evdenoise reads and writes, and how a file's format is recognised.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace evd {

enum class Format {
  unknown,
  text,     // "t x y p [label]" lines, seconds or microseconds
  csv,      // the same columns separated by commas
  aedat2,   // jAER AEDAT 2.0
  aedat3,   // cAER AEDAT 3.1 (read only)
  aedat4,   // iniVation DV AEDAT 4.0
  evt2,     // Prophesee RAW EVT 2.0
  evt3,     // Prophesee RAW EVT 3.0 (read only)
  dat,      // Prophesee DAT
  hdf5,     // DSEC-style /events/{x,y,t,p}, plus the project's labels
  mat,      // MATLAB struct of columns (ED-KoGTL, DOMEL)
  libcaer,  // headerless 8-byte libcaer polarity records (read only)
};

std::string_view format_name(Format format);
// Accepts the names format_name() gives ("aedat4", "evt3", ...); nullopt otherwise.
std::optional<Format> parse_format(std::string_view name);
std::vector<Format> readable_formats();
std::vector<Format> writable_formats();
bool can_write(Format format);
// Whether the format's writer stores per-event labels (text, CSV, AEDAT 2.0 for DAVIS
// addresses, HDF5, MAT).
bool can_write_labels(Format format);

// Recognises a file by its first bytes (magic numbers, header lines); Format::unknown when the
// content does not say. Headerless streams (libcaer records, EVT 3.0 payloads) are not
// recognisable by content.
Format detect_format_by_content(std::string_view first_bytes);
// Recognises a format from a file name's ending (".aedat4", ".raw", ".libcaer-payload.bin", ...).
Format detect_format_by_extension(std::string_view path);
// Content first, then extension; Format::unknown when neither says.
Format detect_format(const std::string& path);

// Where events are read from or written to: a file; "-", standard input or output; a server of
// the DV network stream to connect to, "tcp://HOST:PORT"; or, for output, a server to be,
// "tcp-listen://HOST:PORT" (docs/network-protocol.md). Pipes and sockets are live: read in the
// pieces that arrive, written chunk by chunk.
enum class Endpoint { file, standard_stream, tcp_connect, tcp_listen };
Endpoint endpoint_of(std::string_view location);

}  // namespace evd
