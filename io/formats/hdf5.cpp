// DSEC-style HDF5 (formats.md §9): /events/{x,y,t,p} columns, /t_offset, /ms_to_idx; plus the
// project's /events/label and root attributes width and height.
#include <hdf5.h>

#include <array>
#include <limits>
#include <utility>
#include <optional>

#include "io/detail/file_sink.hpp"
#include "io/detail/hdf5_handle.hpp"
#include "io/detail/formats.hpp"
#include "io/detail/reader_base.hpp"

namespace evd::detail {
namespace {

bool link_exists(hid_t loc, const char* path) {
  // H5Lexists needs each parent to exist; check "events" before "events/x".
  std::string partial;
  std::string p(path);
  std::size_t pos = 0;
  while (pos != std::string::npos) {
    pos = p.find('/', pos + 1);
    partial = p.substr(0, pos);
    if (H5Lexists(loc, partial.c_str(), H5P_DEFAULT) <= 0) return false;
  }
  return true;
}

std::optional<std::int64_t> read_int_attribute(hid_t loc, const char* name) {
  if (H5Aexists(loc, name) <= 0) return std::nullopt;
  Handle a(H5Aopen(loc, name, H5P_DEFAULT), H5Aclose);
  std::int64_t v = 0;
  if (!a.valid() || H5Aread(a.get(), H5T_NATIVE_INT64, &v) < 0) return std::nullopt;
  return v;
}

class Hdf5Reader final : public ReaderBase {
 public:
  Hdf5Reader(const std::string& path, const ReaderOptions& options) : ReaderBase(path, Format::hdf5, options) {
    silence_hdf5_errors();
    if (H5Fis_hdf5(path.c_str()) <= 0) fail(0, "not an HDF5 file (no valid superblock)");
    file_ = Handle(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
    if (!file_.valid()) fail(0, "HDF5 library cannot open the file");
    if (FILE* f = std::fopen(path.c_str(), "rb")) {
      std::fseek(f, 0, SEEK_END);
      file_size_ = static_cast<std::uint64_t>(std::ftell(f));
      std::fclose(f);
    }
    const char* names[] = {"events/x", "events/y", "events/t", "events/p"};
    for (int i = 0; i < 4; ++i) columns_[i] = open_column(names[i], true);
    if (link_exists(file_.get(), "events/label")) {
      columns_[4] = open_column("events/label", false);
      has_labels_ = true;
    }
    if (link_exists(file_.get(), "t_offset")) {
      Handle d(H5Dopen2(file_.get(), "t_offset", H5P_DEFAULT), H5Dclose);
      if (!d.valid() || H5Dread(d.get(), H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, &t_offset_) < 0)
        fail(0, "dataset /t_offset cannot be read as an integer");
    }
    Geometry g;
    g.width = static_cast<int>(read_int_attribute(file_.get(), "width").value_or(0));
    g.height = static_cast<int>(read_int_attribute(file_.get(), "height").value_or(0));
    settle_geometry(g, "the root attributes width and height");
  }

  std::uint64_t bytes_read() const override {
    return total_ ? static_cast<std::uint64_t>(static_cast<double>(file_size_) * static_cast<double>(next_) / static_cast<double>(total_)) : 0;
  }

 private:
  Handle open_column(const char* name, bool required) {
    if (!link_exists(file_.get(), name)) {
      if (required) fail(0, std::string("no dataset /") + name + " (DSEC layout: /events/{x,y,t,p})");
      return {};
    }
    Handle d(H5Dopen2(file_.get(), name, H5P_DEFAULT), H5Dclose);
    if (!d.valid()) fail(0, std::string("cannot open dataset /") + name);
    check_filters(d.get(), name);
    Handle space(H5Dget_space(d.get()), H5Sclose);
    hsize_t dims[2] = {0, 0};
    if (H5Sget_simple_extent_ndims(space.get()) != 1) fail(0, std::string("dataset /") + name + " is not 1-D");
    H5Sget_simple_extent_dims(space.get(), dims, nullptr);
    Handle type(H5Dget_type(d.get()), H5Tclose);
    if (H5Tget_class(type.get()) != H5T_INTEGER) fail(0, std::string("dataset /") + name + " is not of an integer type");
    if (total_set_ && dims[0] != total_)
      fail(0, std::string("dataset /") + name + " has " + std::to_string(dims[0]) + " elements, /events/x has " + std::to_string(total_));
    total_ = dims[0];
    total_set_ = true;
    return d;
  }

  void check_filters(hid_t dataset, const char* name) {
    Handle plist(H5Dget_create_plist(dataset), H5Pclose);
    const int n = H5Pget_nfilters(plist.get());
    for (int i = 0; i < n; ++i) {
      unsigned flags = 0, config = 0;
      size_t cd_n = 0;
      char filter_name[64] = {0};
      const H5Z_filter_t id = H5Pget_filter2(plist.get(), static_cast<unsigned>(i), &flags, &cd_n, nullptr, sizeof filter_name, filter_name, &config);
      if (H5Zfilter_avail(id) <= 0) {
        const std::string plugin = id == 32001 ? " (Blosc: install Debian's hdf5-filter-plugin-blosc-serial or set HDF5_PLUGIN_PATH)" : "";
        fail(0, std::string("dataset /") + name + " needs HDF5 filter " + std::to_string(id) + " '" + filter_name +
                    "', which is not available" + plugin);
      }
    }
  }

  void read_column(int index, hid_t mem_type, void* out, hsize_t start, hsize_t count) {
    Handle file_space(H5Dget_space(columns_[index].get()), H5Sclose);
    H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, &start, nullptr, &count, nullptr);
    Handle mem_space(H5Screate_simple(1, &count, nullptr), H5Sclose);
    if (H5Dread(columns_[index].get(), mem_type, mem_space.get(), file_space.get(), H5P_DEFAULT, out) < 0)
      fail(0, "reading elements " + std::to_string(start) + ".." + std::to_string(start + count) + " of column " +
                  std::to_string(index) + " failed (corrupt data or a missing filter)");
  }

  void decode(EventChunk& out, std::size_t max_events) override {
    if (next_ >= total_) {
      finished_ = true;
      return;
    }
    const hsize_t count = std::min<hsize_t>(max_events, total_ - next_);
    const auto n = static_cast<std::size_t>(count);
    x_.resize(n);
    y_.resize(n);
    t_.resize(n);
    p_.resize(n);
    read_column(0, H5T_NATIVE_INT32, x_.data(), next_, count);
    read_column(1, H5T_NATIVE_INT32, y_.data(), next_, count);
    read_column(2, H5T_NATIVE_INT64, t_.data(), next_, count);
    read_column(3, H5T_NATIVE_UINT8, p_.data(), next_, count);
    if (has_labels_) {
      label_.resize(n);
      read_column(4, H5T_NATIVE_UINT8, label_.data(), next_, count);
      for (std::size_t i = 0; i < n; ++i) admit(out, t_[i] + t_offset_, x_[i], y_[i], p_[i], label_[i] != 0);
    } else {
      for (std::size_t i = 0; i < n; ++i) admit(out, t_[i] + t_offset_, x_[i], y_[i], p_[i]);
    }
    next_ += count;
  }

  Handle file_;
  std::array<Handle, 5> columns_;
  hsize_t total_ = 0;
  bool total_set_ = false;
  hsize_t next_ = 0;
  std::int64_t t_offset_ = 0;
  std::vector<std::int32_t> x_, y_;
  std::vector<std::int64_t> t_;
  std::vector<std::uint8_t> p_, label_;
};

class Hdf5Writer final : public EventWriter {
 public:
  Hdf5Writer(const std::string& path, const WriterOptions& options)
      : path_(path), geometry_(options.geometry), write_labels_(options.write_labels) {
    silence_hdf5_errors();
    file_ = Handle(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose);
    if (!file_.valid()) throw FormatError(path, 0, "cannot create HDF5 file");
    Handle group_plist(H5Pcreate(H5P_GROUP_CREATE), H5Pclose);
    H5Pset_obj_track_times(group_plist.get(), false);
    group_ = Handle(H5Gcreate2(file_.get(), "events", H5P_DEFAULT, group_plist.get(), H5P_DEFAULT), H5Gclose);
    write_attribute("width", geometry_.width);
    write_attribute("height", geometry_.height);
    x_ = create_column(group_.get(), "x", H5T_STD_U16LE);
    y_ = create_column(group_.get(), "y", H5T_STD_U16LE);
    p_ = create_column(group_.get(), "p", H5T_STD_U8LE);
    t_ = create_column(group_.get(), "t", H5T_STD_I64LE);
    ms_to_idx_ = create_column(file_.get(), "ms_to_idx", H5T_STD_U64LE);
  }

  void write(const EventChunk& chunk) override {
    if (chunk.empty()) return;
    if (!started_) {
      started_ = true;
      t_offset_ = chunk.events[0].t;
      if (write_labels_ && chunk.has_labels()) label_ = create_column(group_.get(), "label", H5T_STD_U8LE);
    }
    const std::size_t n = chunk.size();
    std::vector<std::uint16_t> xs(n), ys(n);
    std::vector<std::uint8_t> ps(n), labels;
    std::vector<std::int64_t> ts(n);
    std::vector<std::uint64_t> ms;
    for (std::size_t i = 0; i < n; ++i) {
      const Event& e = chunk.events[i];
      check_event(path_, geometry_, e, events_written_ + i);
      const std::int64_t rel = e.t - t_offset_;
      if (rel < previous_rel_) throw FormatError(path_, events_written_ + i, "events must come in time order", "event index");
      previous_rel_ = rel;
      xs[i] = static_cast<std::uint16_t>(e.x);
      ys[i] = static_cast<std::uint16_t>(e.y);
      ps[i] = e.p != 0;
      ts[i] = rel;
      while (static_cast<std::int64_t>(next_ms_) * 1000 <= rel) {
        ms.push_back(events_written_ + i);
        ++next_ms_;
      }
    }
    if (label_.valid()) {
      labels.assign(n, kReal);
      if (chunk.has_labels())
        for (std::size_t i = 0; i < n; ++i) labels[i] = chunk.labels[i] != 0;
    }
    append(x_.get(), H5T_NATIVE_UINT16, xs.data(), events_written_, n);
    append(y_.get(), H5T_NATIVE_UINT16, ys.data(), events_written_, n);
    append(p_.get(), H5T_NATIVE_UINT8, ps.data(), events_written_, n);
    append(t_.get(), H5T_NATIVE_INT64, ts.data(), events_written_, n);
    if (label_.valid()) append(label_.get(), H5T_NATIVE_UINT8, labels.data(), events_written_, n);
    append(ms_to_idx_.get(), H5T_NATIVE_UINT64, ms.data(), ms_written_, ms.size());
    ms_written_ += ms.size();
    events_written_ += n;
  }

  void close() override {
    if (!file_.valid()) return;
    Handle space(H5Screate(H5S_SCALAR), H5Sclose);
    Handle untimed(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
    H5Pset_obj_track_times(untimed.get(), false);
    Handle d(H5Dcreate2(file_.get(), "t_offset", H5T_STD_I64LE, space.get(), H5P_DEFAULT, untimed.get(), H5P_DEFAULT), H5Dclose);
    if (!d.valid() || H5Dwrite(d.get(), H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, &t_offset_) < 0)
      throw FormatError(path_, 0, "cannot write /t_offset");
    d = Handle();
    for (Handle* h : {&x_, &y_, &p_, &t_, &label_, &ms_to_idx_}) *h = Handle();
    group_ = Handle();
    if (H5Fflush(file_.get(), H5F_SCOPE_GLOBAL) < 0) throw FormatError(path_, 0, "HDF5 flush failed");
    file_ = Handle();
  }

 private:
  Handle create_column(hid_t loc, const char* name, hid_t file_type) {
    const hsize_t initial = 0, unlimited = H5S_UNLIMITED, chunk = 16384;
    Handle space(H5Screate_simple(1, &initial, &unlimited), H5Sclose);
    Handle plist(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
    H5Pset_chunk(plist.get(), 1, &chunk);
    H5Pset_shuffle(plist.get());
    H5Pset_deflate(plist.get(), 4);
    H5Pset_obj_track_times(plist.get(), false);  // HDF5 stamps objects with the wall clock otherwise: same input, different bytes
    Handle d(H5Dcreate2(loc, name, file_type, space.get(), H5P_DEFAULT, plist.get(), H5P_DEFAULT), H5Dclose);
    if (!d.valid()) throw FormatError(path_, 0, std::string("cannot create dataset ") + name);
    return d;
  }

  void append(hid_t dataset, hid_t mem_type, const void* data, hsize_t at, std::size_t n) {
    if (n == 0) return;
    const hsize_t size = at + n, count = n;
    if (H5Dset_extent(dataset, &size) < 0) throw FormatError(path_, at, "cannot extend dataset", "event index");
    Handle file_space(H5Dget_space(dataset), H5Sclose);
    H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, &at, nullptr, &count, nullptr);
    Handle mem_space(H5Screate_simple(1, &count, nullptr), H5Sclose);
    if (H5Dwrite(dataset, mem_type, mem_space.get(), file_space.get(), H5P_DEFAULT, data) < 0)
      throw FormatError(path_, at, "HDF5 write failed", "event index");
  }

  void write_attribute(const char* name, std::int64_t value) {
    Handle space(H5Screate(H5S_SCALAR), H5Sclose);
    Handle a(H5Acreate2(file_.get(), name, H5T_STD_I64LE, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
    if (!a.valid() || H5Awrite(a.get(), H5T_NATIVE_INT64, &value) < 0)
      throw FormatError(path_, 0, std::string("cannot write attribute ") + name);
  }

  std::string path_;
  Geometry geometry_;
  bool write_labels_;
  Handle file_, group_, x_, y_, p_, t_, label_, ms_to_idx_;
  bool started_ = false;
  std::int64_t t_offset_ = 0;
  std::int64_t previous_rel_ = std::numeric_limits<std::int64_t>::min();
  std::uint64_t next_ms_ = 0;
  std::uint64_t ms_written_ = 0;
};

}  // namespace

std::unique_ptr<EventReader> make_hdf5_reader(const std::string& path, const ReaderOptions& options) {
  return std::make_unique<Hdf5Reader>(path, options);
}
std::unique_ptr<EventWriter> make_hdf5_writer(const std::string& path, const WriterOptions& options) {
  return std::make_unique<Hdf5Writer>(path, options);
}

}  // namespace evd::detail
