// libFuzzer target for one reader (EVD_FUZZ_FORMAT names it): any byte string must either read
// or fail with FormatError; crashes, sanitizer reports, hangs and other exceptions are bugs.
#include <sys/mman.h>
#include <unistd.h>

#include <cstdint>
#include <string>

#include <evdenoise/reader.hpp>

#ifdef EVD_FUZZ_LINKS_HDF5_COMPONENT
#include "io/detail/hdf5_component.hpp"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  evd::detail::use_linked_hdf5_component(*evd_hdf5_component());
  return 0;
}
#endif

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // The readers take paths; an in-memory file keeps the fuzzer off the disk.
  static const int fd = memfd_create("evd-fuzz", 0);
  if (fd < 0) return 0;
  if (ftruncate(fd, 0) != 0 || pwrite(fd, data, size, 0) != static_cast<ssize_t>(size)) return 0;
  const std::string path = "/proc/self/fd/" + std::to_string(fd);
  evd::ReaderOptions options;
  options.format = evd::Format::EVD_FUZZ_FORMAT;
  options.geometry = {1280, 720};
  options.buffer_bytes = 4096;
  try {
    auto reader = evd::open_reader(path, options);
    evd::EventChunk chunk;
    while (reader->read(chunk, 4096)) {
    }
  } catch (const evd::FormatError&) {
  }
  return 0;
}
