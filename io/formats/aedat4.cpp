// iniVation AEDAT 4.0 (formats.md §3): IOHeader, infoNode XML, packets of size-prefixed
// FlatBuffers, one compressed frame per packet, and the FileDataTable at the end.
#include <cctype>
#include <cstring>
#include <limits>
#include <map>
#include <optional>
#include <pugixml.hpp>
#include <spdlog/spdlog.h>
#include <thread>

#include "event_packet_generated.h"
#include "file_data_table_generated.h"
#include "frame_generated.h"
#include "io/aedat4_table.hpp"
#include "io/aps_frames.hpp"
#include "io/detail/byte_source.hpp"
#include "io/detail/compression.hpp"
#include "io/detail/file_sink.hpp"
#include "io/detail/formats.hpp"
#include "io/detail/packet_server.hpp"
#include "io/detail/reader_base.hpp"
#include "io_header_generated.h"

namespace evd::detail {
namespace {

constexpr char kMagic[] = "#!AER-DAT4.0\r\n";
constexpr std::size_t kMagicSize = 14;
// Bounds a live stream's declared sizes, which no file size checks: an IOHeader is a few kB of
// XML; a DV packet holds at most a few MB of events.
constexpr std::uint32_t kMaxHeaderBytes = 16u << 20;
constexpr std::uint64_t kMaxPacketBytes = 256u << 20;

const char* compression_name(aedat4::CompressionType c) {
  switch (c) {
    case aedat4::CompressionType::NONE: return "NONE";
    case aedat4::CompressionType::LZ4: return "LZ4";
    case aedat4::CompressionType::LZ4_HIGH: return "LZ4_HIGH";
    case aedat4::CompressionType::ZSTD: return "ZSTD";
    case aedat4::CompressionType::ZSTD_HIGH: return "ZSTD_HIGH";
  }
  return "unknown";
}

// The part of an AEDAT 4.0 file every reader needs: the header, the stream list, and a walk over
// the packets that yields the decompressed body of those of one stream.
class Aedat4Container {
 public:
  // A file, or standard input, starts with the magic line; the network stream (a tcp:// source)
  // starts at the IOHeader and has no table (docs/network-protocol.md).
  Aedat4Container(const std::string& path, std::size_t buffer_bytes, const std::atomic<bool>* stop = nullptr)
      : source_(path, buffer_bytes, stop) {
    const std::size_t magic = endpoint_of(path) == Endpoint::tcp_connect ? 0 : kMagicSize;
    const std::size_t have = source_.fill(magic + 4);
    if (magic > 0 && (have < kMagicSize || std::memcmp(source_.data(), kMagic, kMagicSize) != 0))
      fail(0, "no '#!AER-DAT4.0' magic: not an AEDAT 4.0 file");
    if (have < magic + 4) fail(magic, have == 0 ? "the stream ended before its IOHeader" : "stream ends inside the IOHeader size");
    const std::uint32_t size = load_le32(source_.data() + magic);
    const bool too_long = source_.live() ? size > kMaxHeaderBytes : magic + 4 + std::uint64_t{size} > source_.file_size();
    if (size < 12 || too_long)
      fail(magic, "IOHeader size " + std::to_string(size) +
                      (source_.live() ? " is not plausible" : " does not fit the file of " + std::to_string(source_.file_size()) + " bytes"));
    std::vector<std::uint8_t> header(size + 4);
    if (source_.fill(header.size() + magic) < header.size() + magic) fail(magic, "the stream ends inside the IOHeader");
    std::memcpy(header.data(), source_.data() + magic, header.size());
    source_.consume(magic + header.size());
    // Verified with its size prefix, so that its int64 is 8-aligned (docs/network-protocol.md §2).
    flatbuffers::Verifier verifier(header.data(), header.size());
    if (!aedat4::VerifySizePrefixedIOHeaderBuffer(verifier))
      fail(magic, "IOHeader is not a valid 'IOHE' FlatBuffer");
    const auto* io = aedat4::GetSizePrefixedIOHeader(header.data());
    compression_ = io->compression();
    if (compression_ < aedat4::CompressionType::NONE || compression_ > aedat4::CompressionType::ZSTD_HIGH)
      fail(magic, "unknown compression " + std::to_string(static_cast<int>(compression_)));
    const std::int64_t table = io->dataTablePosition();
    table_position_ = table;
    if (source_.live())  // the packets end at the table, or with the stream
      data_end_ = table > 0 ? static_cast<std::uint64_t>(table) : std::numeric_limits<std::uint64_t>::max();
    else
      data_end_ = table > 0 && static_cast<std::uint64_t>(table) <= source_.file_size() ? static_cast<std::uint64_t>(table)
                                                                                         : source_.file_size();
    if (io->infoNode()) parse_info(io->infoNode()->str(), magic + 4);
  }

  const std::vector<StreamDescription>& streams() const { return streams_; }
  const std::string& path() const { return source_.path(); }
  ByteSource& source() { return source_; }
  const ByteSource& source() const { return source_; }

  // The first stream of `type`, or the one `wanted` names by id or originalOutputName.
  std::optional<StreamDescription> find_stream(const std::string& type, const std::string& wanted) const {
    for (const auto& s : streams_) {
      if (s.type != type) continue;
      if (wanted.empty() || wanted == s.name || wanted == std::to_string(s.id)) return s;
    }
    return std::nullopt;
  }

  // Advances to the next packet of `stream_id` and decompresses its body into `body`; false at
  // the end of the packets. Other packets are counted in `skipped` by stream type.
  bool next_packet(int stream_id, std::vector<std::uint8_t>& body, std::map<std::string, std::uint64_t>& skipped) {
    for (;;) {
      const std::uint64_t at = source_.offset();
      if (at >= data_end_) {
        if (source_.live()) drain();
        return false;
      }
      const std::size_t have = source_.fill(8);
      if (have == 0 && source_.live()) return false;  // the sender closed the stream between packets
      if (have < 8) fail(at, "truncated packet header: " + std::to_string(have) + " of 8 bytes");
      const auto id = static_cast<std::int32_t>(load_le32(source_.data()));
      const auto size = static_cast<std::int32_t>(load_le32(source_.data() + 4));
      if (size < 0 || at + 8 + static_cast<std::uint64_t>(size) > data_end_)
        fail(at, "packet of stream " + std::to_string(id) + " declares " + std::to_string(size) +
                     " bytes, past the end of the packets at " + std::to_string(data_end_));
      if (source_.live() && static_cast<std::uint64_t>(size) > kMaxPacketBytes)
        fail(at, "packet of stream " + std::to_string(id) + " declares " + std::to_string(size) + " bytes, more than " +
                     std::to_string(kMaxPacketBytes) + " that any packet holds");
      source_.consume(8);
      if (id != stream_id) {
        skipped[type_of(id) + " packets"] += 1;
        source_.skip(static_cast<std::uint64_t>(size));
        continue;
      }
      body_offset_ = at + 8;
      const auto n = static_cast<std::size_t>(size);
      if (source_.fill(n) < n) fail(at + 8, "packet body truncated by end of stream");
      decompress(source_.data(), n, body);
      source_.consume(n);
      return true;
    }
  }

  std::uint64_t body_offset() const { return body_offset_; }
  // The FileDataTable as a size-prefixed FlatBuffer; empty when the file has none.
  std::vector<std::uint8_t> table_buffer() {
    std::vector<std::uint8_t> out;
    if (table_position_ <= 0 || static_cast<std::uint64_t>(table_position_) >= source_.file_size()) return out;
    const auto at = static_cast<std::uint64_t>(table_position_);
    const auto n = static_cast<std::size_t>(source_.file_size() - at);
    source_.seek(at);
    if (source_.fill(n) < n) fail(at, "table truncated");
    const std::uint8_t* p = source_.data();
    static constexpr std::uint8_t lz4_magic[] = {0x04, 0x22, 0x4D, 0x18}, zstd_magic[] = {0x28, 0xB5, 0x2F, 0xFD};
    body_offset_ = at;
    const bool compressed = n >= 4 && (std::memcmp(p, lz4_magic, 4) == 0 || std::memcmp(p, zstd_magic, 4) == 0);
    if (compressed) decompress(p, n, out);  // older jAER writes it raw even with compressed packets
    else out.assign(p, p + n);
    return out;
  }
  [[noreturn]] void fail(std::uint64_t offset, const std::string& problem) const {
    throw FormatError(source_.path(), offset, problem);
  }

 private:
  void decompress(const std::uint8_t* in, std::size_t n, std::vector<std::uint8_t>& out) {
    const std::size_t max_output = std::min<std::size_t>(std::size_t{256} << 20, n * 256 + 4096);
    try {
      switch (compression_) {
        case aedat4::CompressionType::NONE: out.assign(in, in + n); break;
        case aedat4::CompressionType::LZ4:
        case aedat4::CompressionType::LZ4_HIGH:
          if (n >= 4 && in[0] == 0x28 && in[1] == 0xB5) zstd_frame_decompress(in, n, out, max_output);
          else lz4_frame_decompress(in, n, out, max_output);
          break;
        case aedat4::CompressionType::ZSTD:
        case aedat4::CompressionType::ZSTD_HIGH:
          if (n >= 4 && in[0] == 0x04 && in[1] == 0x22) lz4_frame_decompress(in, n, out, max_output);
          else zstd_frame_decompress(in, n, out, max_output);
          break;
      }
    } catch (const CompressionError& e) {
      fail(body_offset_, std::string(compression_name(compression_)) + " packet body: " + e.what());
    }
  }

  // A piped file's table follows its packets; reading on to the end lets the sender finish
  // writing rather than meet a closed pipe.
  void drain() {
    while (source_.fill(1) > 0) source_.consume(source_.available());
  }

  std::string type_of(int id) const {
    for (const auto& s : streams_)
      if (s.id == id) return s.type;
    return "undeclared-stream";
  }

  void parse_info(const std::string& xml, std::uint64_t at) {
    pugi::xml_document doc;
    if (!doc.load_string(xml.c_str())) fail(at, "infoNode is not valid XML");
    const pugi::xml_node out_info = doc.child("dv").find_child_by_attribute("node", "name", "outInfo");
    for (const pugi::xml_node node : out_info.children("node")) {
      StreamDescription s;
      s.id = node.attribute("name").as_int(-1);
      s.type = node.find_child_by_attribute("attr", "key", "typeIdentifier").text().as_string();
      s.name = node.find_child_by_attribute("attr", "key", "originalOutputName").text().as_string();
      const pugi::xml_node info = node.find_child_by_attribute("node", "name", "info");
      s.geometry.width = info.find_child_by_attribute("attr", "key", "sizeX").text().as_int(0);
      s.geometry.height = info.find_child_by_attribute("attr", "key", "sizeY").text().as_int(0);
      s.source = info.find_child_by_attribute("attr", "key", "source").text().as_string();
      if (s.id >= 0) streams_.push_back(s);
    }
  }

  ByteSource source_;
  std::int64_t table_position_ = -1;
  aedat4::CompressionType compression_ = aedat4::CompressionType::NONE;
  std::uint64_t data_end_ = 0;
  std::uint64_t body_offset_ = 0;
  std::vector<StreamDescription> streams_;
};

class Aedat4Reader final : public ReaderBase {
 public:
  Aedat4Reader(const std::string& path, const ReaderOptions& options)
      : ReaderBase(path, Format::aedat4, options),
        container_(std::make_unique<Aedat4Container>(path, options.buffer_bytes, options.stop)),
        reconnect_(options.reconnect && endpoint_of(path) == Endpoint::tcp_connect) {
    file_size_ = container_->source().file_size();
    live_ = container_->source().live();
    streams_ = container_->streams();
    stream_id_ = event_stream(*container_).id;
    settle_geometry(event_stream(*container_).geometry, "the infoNode (sizeX, sizeY)");
  }
  std::uint64_t bytes_read() const override { return container_->source().offset(); }

 private:
  StreamDescription event_stream(const Aedat4Container& c) const {
    const auto stream = c.find_stream("EVTS", options_.aedat4_stream);
    if (!stream)
      throw FormatError(path_, kMagicSize + 4,
                        options_.aedat4_stream.empty() ? "the infoNode declares no EVTS (event) stream"
                                                       : "no EVTS stream named '" + options_.aedat4_stream + "'");
    return *stream;
  }

  bool stopped() const { return options_.stop && options_.stop->load(); }

  // The server went away (closed, or broke off): connect again, waiting 0.1 s, then twice as
  // long each time up to 5 s, until it answers or the stop flag is set. The new connection must
  // describe the same sensor.
  bool reconnect(const std::string& why) {
    spdlog::warn("{}: {}; reconnecting", path_, why);
    for (double wait_s = 0.1;; wait_s = std::min(5.0, wait_s * 2)) {
      for (double slept = 0; slept < wait_s; slept += 0.05) {
        if (stopped()) return false;
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
      }
      try {
        auto fresh = std::make_unique<Aedat4Container>(path_, options_.buffer_bytes, options_.stop);
        const StreamDescription stream = event_stream(*fresh);
        if (stream.geometry.known() && stream.geometry != geometry_)
          throw FormatError(path_, 0, "the server now describes a " + stream.geometry.to_string() + " sensor, not " + geometry_.to_string());
        container_ = std::move(fresh);
        stream_id_ = stream.id;
        element_count_ = next_element_ = 0;
        packet_ = nullptr;
        spdlog::info("{}: reconnected", path_);
        return true;
      } catch (const FormatError& e) {
        if (std::string_view(e.problem()).find("the server now describes") == 0) throw;
        spdlog::debug("{}: {}", path_, e.what());
      }
    }
  }

  void decode(EventChunk& out, std::size_t max_events) override {
    if (next_element_ >= element_count_) {
      bool more = false;
      try {
        more = container_->next_packet(stream_id_, body_, stats_.skipped);
      } catch (const FormatError& e) {
        if (!reconnect_ || stopped()) throw;
        if (!reconnect("the stream broke off (" + e.problem() + " at byte " + std::to_string(e.offset()) + ")")) finished_ = true;
        return;
      }
      if (!more) {
        if (!reconnect_ || stopped() || !reconnect("the server closed the stream")) finished_ = true;
        return;
      }
      flatbuffers::Verifier verifier(body_.data(), body_.size());
      if (!aedat4::VerifySizePrefixedEventPacketBuffer(verifier))
        container_->fail(container_->body_offset(), "packet of stream " + std::to_string(stream_id_) +
                                                        " is not a valid 'EVTS' FlatBuffer after decompression");
      const auto* elements = aedat4::GetSizePrefixedEventPacket(body_.data())->elements();
      packet_ = elements;
      element_count_ = elements ? elements->size() : 0;
      next_element_ = 0;
    }
    // The verifier checks the vector's length word but not that its 8-byte-aligned structs are
    // aligned in a corrupt buffer, so the 16-byte events are read as bytes (formats.md §3.3).
    if (!packet_) return;  // a packet without an elements vector holds no events
    const auto* bytes = reinterpret_cast<const std::uint8_t*>(packet_->Data());
    const std::size_t end = std::min<std::size_t>(element_count_, next_element_ + max_events);
    for (; next_element_ < end; ++next_element_) {
      const std::uint8_t* e = bytes + 16 * next_element_;
      admit(out, static_cast<std::int64_t>(load_le64(e)), static_cast<std::int16_t>(load_le16(e + 8)),
            static_cast<std::int16_t>(load_le16(e + 10)), e[12] != 0);
    }
  }

  std::unique_ptr<Aedat4Container> container_;
  bool reconnect_;
  int stream_id_ = 0;
  std::vector<std::uint8_t> body_;
  const flatbuffers::Vector<const aedat4::Event*>* packet_ = nullptr;
  std::size_t element_count_ = 0;
  std::size_t next_element_ = 0;
};

std::string info_xml(const Geometry& g, const std::string& compression, const std::string& camera) {
  const std::string base = "/mainloop/evdenoise/outInfo/";
  return "<dv version=\"2.0\">\n"
         " <node name=\"outInfo\" path=\"" + base + "\">\n"
         "  <node name=\"0\" path=\"" + base + "0/\">\n"
         "   <attr key=\"compression\" type=\"string\">" + compression + "</attr>\n"
         "   <attr key=\"originalModuleName\" type=\"string\">evdenoise</attr>\n"
         "   <attr key=\"originalOutputName\" type=\"string\">events</attr>\n"
         "   <attr key=\"typeDescription\" type=\"string\">Array of events (polarity ON/OFF).</attr>\n"
         "   <attr key=\"typeIdentifier\" type=\"string\">EVTS</attr>\n"
         "   <node name=\"info\" path=\"" + base + "0/info/\">\n"
         "    <attr key=\"sizeX\" type=\"int\">" + std::to_string(g.width) + "</attr>\n"
         "    <attr key=\"sizeY\" type=\"int\">" + std::to_string(g.height) + "</attr>\n"
         "    <attr key=\"source\" type=\"string\">" + camera + "</attr>\n"
         "   </node>\n"
         "  </node>\n"
         " </node>\n"
         "</dv>\n";
}

// Writes a file (magic, IOHeader, packets, then the seek table, patched into the header), standard
// output (the same without the table, which needs seeking), or serves the network stream
// (IOHeader and packets, no magic and no table).
class Aedat4Writer final : public EventWriter {
 public:
  Aedat4Writer(const std::string& path, const WriterOptions& options)
      : path_(path), geometry_(options.geometry), compression_(static_cast<aedat4::CompressionType>(options.aedat4_compression)) {
    std::string camera;
    for (char c : options.camera_name)
      if (std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-') camera.push_back(c);
    info_ = info_xml(geometry_, compression_name(compression_), camera.empty() ? "evdenoise" : camera);
    header_ = build_header(-1);
    if (endpoint_of(path) == Endpoint::tcp_listen) {
      server_ = std::make_unique<PacketServer>(path, header_, options.client_buffer_bytes, options.max_clients);
      server_->wait_for_clients(options.wait_clients, options.stop);
    } else {
      sink_.emplace(path);
      sink_->write(kMagic, kMagicSize);
      sink_->write(header_.data(), header_.size());
    }
    pending_.reserve(kEventsPerPacket);
  }

  void write(const EventChunk& chunk) override {
    for (const Event& e : chunk.events) {
      check_event(path_, geometry_, e, events_written_);
      if (e.t < previous_t_) throw FormatError(path_, events_written_, "events must come in time order", "event index");
      previous_t_ = e.t;
      pending_.push_back(e);
      ++events_written_;
      if (pending_.size() == kEventsPerPacket) write_packet();
    }
  }

  void flush() override {
    write_packet();
    if (sink_) sink_->flush_through();
  }

  void close() override {
    if (closed_) return;
    closed_ = true;
    write_packet();
    if (server_) {
      server_->close();
      return;
    }
    if (!sink_->seekable()) {
      sink_->close();
      return;
    }
    flatbuffers::FlatBufferBuilder fbb;
    std::vector<flatbuffers::Offset<aedat4::FileDataDefinition>> entries;
    for (const auto& d : table_) {
      aedat4::PacketHeader info(0, d.size);
      entries.push_back(aedat4::CreateFileDataDefinition(fbb, d.offset, &info, d.count, d.first_t, d.last_t));
    }
    fbb.FinishSizePrefixed(aedat4::CreateFileDataTable(fbb, fbb.CreateVector(entries)), "FTAB");
    const std::uint64_t table_at = sink_->offset();
    const auto body = compress(fbb.GetBufferPointer(), fbb.GetSize());
    sink_->write(body.data(), body.size());
    const auto header = build_header(static_cast<std::int64_t>(table_at));
    if (header.size() != header_.size())
      throw FormatError(path_, kMagicSize, "rebuilt IOHeader changed length; cannot patch it in place");
    sink_->patch(kMagicSize, header.data(), header.size());
    sink_->close();
  }

 private:
  static constexpr std::size_t kEventsPerPacket = 8192;
  struct TableEntry {
    std::int64_t offset;
    std::int32_t size;
    std::int64_t count, first_t, last_t;
  };

  std::vector<std::uint8_t> build_header(std::int64_t table_position) const {
    flatbuffers::FlatBufferBuilder fbb;
    fbb.ForceDefaults(true);  // so that dataTablePosition = -1 is stored and can be patched
    const auto info = fbb.CreateString(info_);
    fbb.FinishSizePrefixed(aedat4::CreateIOHeader(fbb, compression_, table_position, info), "IOHE");
    return {fbb.GetBufferPointer(), fbb.GetBufferPointer() + fbb.GetSize()};
  }

  std::vector<std::uint8_t> compress(const std::uint8_t* data, std::size_t size) const {
    switch (compression_) {
      case aedat4::CompressionType::LZ4: return lz4_frame_compress(data, size, false);
      case aedat4::CompressionType::LZ4_HIGH: return lz4_frame_compress(data, size, true);
      case aedat4::CompressionType::ZSTD: return zstd_frame_compress(data, size, false);
      case aedat4::CompressionType::ZSTD_HIGH: return zstd_frame_compress(data, size, true);
      case aedat4::CompressionType::NONE: break;
    }
    return {data, data + size};
  }

  void write_packet() {
    if (pending_.empty()) return;
    flatbuffers::FlatBufferBuilder fbb(pending_.size() * 16 + 64);
    std::vector<aedat4::Event> events;
    events.reserve(pending_.size());
    for (const Event& e : pending_) events.emplace_back(e.t, e.x, e.y, e.p != 0);
    fbb.FinishSizePrefixed(aedat4::CreateEventPacket(fbb, fbb.CreateVectorOfStructs(events)), "EVTS");
    const auto body = compress(fbb.GetBufferPointer(), fbb.GetSize());
    std::uint8_t header[8];
    store_le32(header, 0);
    store_le32(header + 4, static_cast<std::uint32_t>(body.size()));
    if (server_) {  // one message, so that a client joins between packets
      auto message = std::make_shared<std::vector<std::uint8_t>>(8 + body.size());
      std::memcpy(message->data(), header, 8);
      std::memcpy(message->data() + 8, body.data(), body.size());
      server_->broadcast(std::move(message));
    } else {
      sink_->write(header, 8);
      table_.push_back({static_cast<std::int64_t>(sink_->offset()), static_cast<std::int32_t>(body.size()),
                        static_cast<std::int64_t>(pending_.size()), pending_.front().t, pending_.back().t});
      sink_->write(body.data(), body.size());
    }
    pending_.clear();
  }

  std::string path_;
  std::optional<FileSink> sink_;
  std::unique_ptr<PacketServer> server_;
  Geometry geometry_;
  aedat4::CompressionType compression_;
  std::string info_;
  std::vector<std::uint8_t> header_;
  std::vector<Event> pending_;
  std::vector<TableEntry> table_;
  std::int64_t previous_t_ = std::numeric_limits<std::int64_t>::min();
  bool closed_ = false;
};

// OpenCV type codes of the frame formats DV writes: 0 8UC1, 2 16UC1, 16 8UC3, 24 8UC4.
bool to_gray8(int format, const std::uint8_t* px, std::size_t n_pixels, std::size_t bytes, std::vector<std::uint8_t>& out) {
  out.resize(n_pixels);
  std::size_t channels = 1, depth = 1;
  switch (format) {
    case 0: break;
    case 2: depth = 2; break;
    case 16: channels = 3; break;
    case 24: channels = 4; break;
    default: return false;
  }
  if (bytes < n_pixels * channels * depth) return false;
  for (std::size_t i = 0; i < n_pixels; ++i) {
    if (depth == 2) {
      out[i] = static_cast<std::uint8_t>(load_le16(px + 2 * i) >> 8);
    } else if (channels == 1) {
      out[i] = px[i];
    } else {  // BGR(A): ITU-R 601 luma
      const std::uint8_t* c = px + i * channels;
      out[i] = static_cast<std::uint8_t>((29 * c[0] + 150 * c[1] + 77 * c[2] + 128) >> 8);
    }
  }
  return true;
}

}  // namespace

std::unique_ptr<EventReader> make_aedat4_reader(const std::string& path, const ReaderOptions& options) {
  return std::make_unique<Aedat4Reader>(path, options);
}
std::unique_ptr<EventWriter> make_aedat4_writer(const std::string& path, const WriterOptions& options) {
  return std::make_unique<Aedat4Writer>(path, options);
}

}  // namespace evd::detail

namespace evd {

std::vector<Aedat4PacketEntry> read_aedat4_table(const std::string& path) {
  detail::Aedat4Container container(path, std::size_t{1} << 20);
  const std::vector<std::uint8_t> buffer = container.table_buffer();
  std::vector<Aedat4PacketEntry> table;
  if (buffer.empty()) return table;
  flatbuffers::Verifier verifier(buffer.data(), buffer.size());
  if (!aedat4::VerifySizePrefixedFileDataTableBuffer(verifier))
    container.fail(container.body_offset(), "the FileDataTable is not a valid 'FTAB' FlatBuffer");
  const auto* entries = aedat4::GetSizePrefixedFileDataTable(buffer.data())->Table();
  if (!entries) return table;
  detail::ByteSource& source = container.source();
  for (const auto* d : *entries) {
    Aedat4PacketEntry e;
    const auto* info = d->PacketInfo();
    e.stream_id = info ? info->StreamID() : 0;
    e.size = info ? info->Size() : 0;
    e.elements = d->NumElements();
    e.first_t = d->TimestampStart();
    e.last_t = d->TimestampEnd();
    // DV points ByteOffset at the body, legacy jAER at the header: look which holds the header.
    const auto holds_header = [&](std::int64_t at) {
      if (at < 0 || static_cast<std::uint64_t>(at) + 8 > source.file_size()) return false;
      source.seek(static_cast<std::uint64_t>(at));
      if (source.fill(8) < 8) return false;
      return static_cast<std::int32_t>(detail::load_le32(source.data())) == e.stream_id &&
             static_cast<std::int32_t>(detail::load_le32(source.data() + 4)) == e.size;
    };
    if (holds_header(d->ByteOffset() - 8)) e.header_offset = static_cast<std::uint64_t>(d->ByteOffset() - 8);
    else if (holds_header(d->ByteOffset())) e.header_offset = static_cast<std::uint64_t>(d->ByteOffset());
    else container.fail(static_cast<std::uint64_t>(std::max<std::int64_t>(0, d->ByteOffset())),
                        "table entry points at no packet header of stream " + std::to_string(e.stream_id));
    table.push_back(e);
  }
  return table;
}

std::size_t for_each_aps_frame(const std::string& path, const std::function<void(const ApsFrame&)>& on_frame) {
  detail::Aedat4Container container(path, std::size_t{1} << 20);
  const auto stream = container.find_stream("FRME", "");
  if (!stream) return 0;
  std::vector<std::uint8_t> body;
  std::map<std::string, std::uint64_t> skipped;
  std::size_t count = 0;
  ApsFrame frame;
  while (container.next_packet(stream->id, body, skipped)) {
    flatbuffers::Verifier verifier(body.data(), body.size());
    if (!aedat4::VerifySizePrefixedFrameBuffer(verifier))
      container.fail(container.body_offset(), "packet is not a valid 'FRME' FlatBuffer after decompression");
    const auto* f = aedat4::GetSizePrefixedFrame(body.data());
    frame.t = f->timestamp();
    frame.exposure_start = f->timestampStartOfExposure();
    frame.exposure_end = f->timestampEndOfExposure();
    frame.width = f->sizeX();
    frame.height = f->sizeY();
    frame.position_x = f->positionX();
    frame.position_y = f->positionY();
    const std::size_t n = frame.width > 0 && frame.height > 0 ? std::size_t(frame.width) * std::size_t(frame.height) : 0;
    const auto* px = f->pixels();
    if (!px || !detail::to_gray8(f->format(), px->data(), n, px->size(), frame.pixels))
      container.fail(container.body_offset(), "frame pixels do not match its size " + std::to_string(frame.width) + "x" +
                                                  std::to_string(frame.height) + " and format " + std::to_string(f->format()));
    on_frame(frame);
    ++count;
  }
  return count;
}

}  // namespace evd
