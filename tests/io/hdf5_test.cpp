// DSEC-style HDF5 (formats.md §9): ms_to_idx against a brute-force scan, and a file without
// t_offset (written here with the HDF5 C API, as a third-party tool would) reads with offset 0.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <evdenoise/reader.hpp>
#include <evdenoise/writer.hpp>
#include "tests/support.hpp"

namespace evd {
namespace {

std::vector<std::uint64_t> read_u64(const std::string& path, const char* name) {
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  const hid_t d = H5Dopen2(f, name, H5P_DEFAULT);
  const hid_t s = H5Dget_space(d);
  hsize_t n = 0;
  H5Sget_simple_extent_dims(s, &n, nullptr);
  std::vector<std::uint64_t> v(n);
  if (n) H5Dread(d, H5T_NATIVE_UINT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  H5Sclose(s);
  H5Dclose(d);
  H5Fclose(f);
  return v;
}

TEST(Hdf5, MsToIdxMatchesABruteForceScan) {
  test::ScratchDir dir;
  const Geometry g{346, 260};
  const EventChunk events = test::random_stream(g, 50'000, 1'000'000'123, 9, false);
  const std::string path = dir.file("e.h5");
  WriterOptions wo;
  wo.geometry = g;
  auto writer = open_writer(path, wo);
  for (std::size_t i = 0; i < events.size(); i += 3000) {
    EventChunk part;
    part.events.assign(events.events.begin() + static_cast<long>(i), events.events.begin() + static_cast<long>(std::min(events.size(), i + 3000)));
    writer->write(part);
  }
  writer->close();
  const auto ms_to_idx = read_u64(path, "ms_to_idx");
  const std::int64_t t0 = events.events.front().t;
  const std::int64_t last_ms = (events.events.back().t - t0) / 1000;
  ASSERT_EQ(ms_to_idx.size(), static_cast<std::size_t>(last_ms + 1));
  for (std::int64_t ms = 0; ms <= last_ms; ++ms) {
    std::size_t first = 0;
    while (events.events[first].t - t0 < 1000 * ms) ++first;
    ASSERT_EQ(ms_to_idx[static_cast<std::size_t>(ms)], first) << "ms " << ms;
  }
}

TEST(Hdf5, FileWithoutTOffsetReadsWithOffsetZero) {
  test::ScratchDir dir;
  const std::string path = dir.file("dsec.h5");
  const hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  const hid_t g = H5Gcreate2(f, "events", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  const hsize_t n = 3;
  const hid_t space = H5Screate_simple(1, &n, nullptr);
  const std::uint16_t x[3] = {0, 639, 5}, y[3] = {0, 479, 6};
  const std::uint32_t t[3] = {10, 20, 4'000'000'000u};
  const std::uint8_t p[3] = {1, 0, 1};
  auto put = [&](const char* name, hid_t type, const void* data) {
    const hid_t d = H5Dcreate2(g, name, type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Dwrite(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data);
    H5Dclose(d);
  };
  put("x", H5T_NATIVE_UINT16, x);
  put("y", H5T_NATIVE_UINT16, y);
  put("t", H5T_NATIVE_UINT32, t);
  put("p", H5T_NATIVE_UINT8, p);
  H5Sclose(space);
  H5Gclose(g);
  H5Fclose(f);
  ReaderOptions o;
  o.geometry = {640, 480};
  const EventChunk c = read_all(path, o);
  ASSERT_EQ(c.size(), 3u);
  EXPECT_EQ(c.events[1], (Event{20, 639, 479, 0}));
  EXPECT_EQ(c.events[2].t, 4'000'000'000);  // uint32 time through type conversion
}

}  // namespace
}  // namespace evd
