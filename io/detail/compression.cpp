#include "io/detail/compression.hpp"

#include <lz4frame.h>
#include <string>
#include <zstd.h>

namespace evd::detail {

void lz4_frame_decompress(const std::uint8_t* in, std::size_t size, std::vector<std::uint8_t>& out, std::size_t max_output) {
  LZ4F_dctx* ctx = nullptr;
  if (LZ4F_isError(LZ4F_createDecompressionContext(&ctx, LZ4F_VERSION))) throw CompressionError("LZ4: no context");
  out.resize(std::min<std::size_t>(std::max<std::size_t>(size * 4, 1024), max_output));
  std::size_t produced = 0;
  std::size_t consumed = 0;
  std::size_t hint = 1;
  while (consumed < size && hint != 0) {
    if (produced == out.size()) {
      if (out.size() >= max_output) {
        LZ4F_freeDecompressionContext(ctx);
        throw CompressionError("LZ4 frame decompresses to more than " + std::to_string(max_output) + " bytes");
      }
      out.resize(std::min(out.size() * 2, max_output));
    }
    std::size_t dst = out.size() - produced;
    std::size_t src = size - consumed;
    hint = LZ4F_decompress(ctx, out.data() + produced, &dst, in + consumed, &src, nullptr);
    if (LZ4F_isError(hint)) {
      const std::string why = LZ4F_getErrorName(hint);
      LZ4F_freeDecompressionContext(ctx);
      throw CompressionError("corrupt LZ4 frame: " + why);
    }
    produced += dst;
    consumed += src;
    if (dst == 0 && src == 0 && produced < out.size()) break;
  }
  LZ4F_freeDecompressionContext(ctx);
  if (hint != 0) throw CompressionError("LZ4 frame ends early (truncated packet)");
  out.resize(produced);
}

void zstd_frame_decompress(const std::uint8_t* in, std::size_t size, std::vector<std::uint8_t>& out, std::size_t max_output) {
  const unsigned long long content = ZSTD_getFrameContentSize(in, size);
  if (content == ZSTD_CONTENTSIZE_ERROR) throw CompressionError("not a zstd frame");
  if (content != ZSTD_CONTENTSIZE_UNKNOWN) {
    if (content > max_output) throw CompressionError("zstd frame declares " + std::to_string(content) + " bytes, too many");
    out.resize(static_cast<std::size_t>(content));
    const std::size_t got = ZSTD_decompress(out.data(), out.size(), in, size);
    if (ZSTD_isError(got)) throw CompressionError(std::string("corrupt zstd frame: ") + ZSTD_getErrorName(got));
    out.resize(got);
    return;
  }
  ZSTD_DStream* stream = ZSTD_createDStream();
  ZSTD_inBuffer input{in, size, 0};
  out.resize(std::max<std::size_t>(size * 4, 1024));
  std::size_t produced = 0;
  std::size_t r = 1;
  while (r != 0) {
    if (produced == out.size()) {
      if (out.size() >= max_output) {
        ZSTD_freeDStream(stream);
        throw CompressionError("zstd frame decompresses to too many bytes");
      }
      out.resize(std::min(out.size() * 2, max_output));
    }
    ZSTD_outBuffer output{out.data() + produced, out.size() - produced, 0};
    r = ZSTD_decompressStream(stream, &output, &input);
    if (ZSTD_isError(r)) {
      const std::string why = ZSTD_getErrorName(r);
      ZSTD_freeDStream(stream);
      throw CompressionError("corrupt zstd frame: " + why);
    }
    produced += output.pos;
    if (r != 0 && input.pos == input.size && output.pos < output.size) {
      ZSTD_freeDStream(stream);
      throw CompressionError("zstd frame ends early (truncated packet)");
    }
  }
  ZSTD_freeDStream(stream);
  out.resize(produced);
}

std::vector<std::uint8_t> lz4_frame_compress(const std::uint8_t* in, std::size_t size, bool high) {
  LZ4F_preferences_t prefs{};
  prefs.frameInfo.blockSizeID = LZ4F_max64KB;
  prefs.frameInfo.blockMode = LZ4F_blockLinked;
  prefs.frameInfo.contentChecksumFlag = LZ4F_noContentChecksum;
  prefs.compressionLevel = high ? 9 : 0;
  std::vector<std::uint8_t> out(LZ4F_compressFrameBound(size, &prefs));
  const std::size_t n = LZ4F_compressFrame(out.data(), out.size(), in, size, &prefs);
  if (LZ4F_isError(n)) throw CompressionError(std::string("LZ4 compression failed: ") + LZ4F_getErrorName(n));
  out.resize(n);
  return out;
}

std::vector<std::uint8_t> zstd_frame_compress(const std::uint8_t* in, std::size_t size, bool high) {
  std::vector<std::uint8_t> out(ZSTD_compressBound(size));
  const std::size_t n = ZSTD_compress(out.data(), out.size(), in, size, high ? ZSTD_maxCLevel() : 3);
  if (ZSTD_isError(n)) throw CompressionError(std::string("zstd compression failed: ") + ZSTD_getErrorName(n));
  out.resize(n);
  return out;
}

}  // namespace evd::detail
