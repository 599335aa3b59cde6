// The packet table at the end of an AEDAT 4.0 file (FileDataTable), for seeking and slicing by
// time without reading the packets.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace evd {

struct Aedat4PacketEntry {
  int stream_id = 0;
  std::uint64_t header_offset = 0;  // file offset of the packet's 8-byte header
  std::int32_t size = 0;            // body bytes
  std::int64_t elements = 0;        // events in an EVTS packet, 1 for a frame
  std::int64_t first_t = -1;        // µs; -1 when the packet has no time
  std::int64_t last_t = -1;
};

// Reads the table whatever the writer: compressed like the packets (DV) or not (older jAER), with
// ByteOffset pointing at the body (DV) or at the header (legacy jAER). Returns an empty table when
// the file has none (dataTablePosition = -1, an interrupted recording). Throws FormatError.
std::vector<Aedat4PacketEntry> read_aedat4_table(const std::string& path);

}  // namespace evd
