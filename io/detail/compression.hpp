// Private: the one-frame-per-packet compression of AEDAT 4.0 (formats.md §3.5).
#pragma once

#include <cstdint>
#include <stdexcept>
#include <vector>

namespace evd::detail {

struct CompressionError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Decompress one LZ4 frame (linked blocks, no content size) or one zstd frame, replacing `out`.
// Throw CompressionError on corrupt input or when the output would exceed `max_output`.
void lz4_frame_decompress(const std::uint8_t* in, std::size_t size, std::vector<std::uint8_t>& out, std::size_t max_output);
void zstd_frame_decompress(const std::uint8_t* in, std::size_t size, std::vector<std::uint8_t>& out, std::size_t max_output);

// As dv-processing writes them: 64 KiB linked blocks, no checksums; `high` picks LZ4 level 9 or
// zstd's maximum level instead of LZ4 level 0 or zstd level 3.
std::vector<std::uint8_t> lz4_frame_compress(const std::uint8_t* in, std::size_t size, bool high);
std::vector<std::uint8_t> zstd_frame_compress(const std::uint8_t* in, std::size_t size, bool high);

}  // namespace evd::detail
