#include "io/graph_dataset.hpp"

#include <hdf5.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <utility>

#include "io/detail/hdf5_handle.hpp"
#include <evdenoise/error.hpp>

namespace evd {
namespace {

using detail::Handle;
using detail::silence_hdf5_errors;

template <class T>
void write_array(const std::string& path, hid_t group, const char* name, hid_t type, const std::vector<T>& data, hsize_t rows, hsize_t cols) {
  const hsize_t dims[2] = {rows, cols};
  Handle space(H5Screate_simple(cols ? 2 : 1, dims, nullptr), H5Sclose);
  Handle plist(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  H5Pset_obj_track_times(plist.get(), false);  // no wall-clock stamps: the same samples, the same bytes
  Handle set(H5Dcreate2(group, name, type, space.get(), H5P_DEFAULT, plist.get(), H5P_DEFAULT), H5Dclose);
  if (!set.valid() || (rows > 0 && H5Dwrite(set.get(), type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()) < 0))
    throw FormatError(path, 0, std::string("cannot write /samples/") + name);
}

template <class T>
std::vector<T> read_array(const std::string& path, hid_t group, const char* name, hid_t type, hsize_t rows, hsize_t cols) {
  Handle set(H5Dopen2(group, name, H5P_DEFAULT), H5Dclose);
  if (!set.valid()) throw FormatError(path, 0, std::string("no dataset /samples/") + name);
  Handle space(H5Dget_space(set.get()), H5Sclose);
  hsize_t dims[2] = {0, 0};
  const int rank = H5Sget_simple_extent_dims(space.get(), dims, nullptr);
  if (rank != (cols ? 2 : 1) || dims[0] != rows || (cols && dims[1] != cols))
    throw FormatError(path, 0, std::string("/samples/") + name + " has the wrong shape for " + std::to_string(rows) + " samples");
  std::vector<T> out(static_cast<std::size_t>(rows * (cols ? cols : 1)));
  if (rows > 0 && H5Dread(set.get(), type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0)
    throw FormatError(path, 0, std::string("cannot read /samples/") + name);
  return out;
}

void write_int_attribute(hid_t group, const char* name, std::int64_t v) {
  Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  Handle a(H5Acreate2(group, name, H5T_STD_I64LE, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  H5Awrite(a.get(), H5T_NATIVE_INT64, &v);
}

std::int64_t read_int_attribute(const std::string& path, hid_t group, const char* name) {
  Handle a(H5Aopen(group, name, H5P_DEFAULT), H5Aclose);
  std::int64_t v = 0;
  if (!a.valid() || H5Aread(a.get(), H5T_NATIVE_INT64, &v) < 0) throw FormatError(path, 0, std::string("no attribute /samples ") + name);
  return v;
}

}  // namespace

std::vector<double> tag_balanced_weights(const GraphSamples& samples, int split, const std::map<std::string, double>& emphasis) {
  std::map<std::string, double> per_tag;
  std::vector<const std::string*> tags;
  for (std::size_t i = 0; i < samples.size(); ++i)
    if (samples.split[i] == split) {
      tags.push_back(&samples.scenes.at(samples.scene[i]).tag);
      per_tag[*tags.back()] += 1;
    }
  std::map<std::string, double> factor;
  double factors = 0;
  for (const auto& [tag, count] : per_tag) factors += factor[tag] = 1;
  for (const auto& [tag, f] : emphasis) {
    if (!per_tag.contains(tag)) {
      std::string known;
      for (const auto& [t, count] : per_tag) known += (known.empty() ? "" : ", ") + t;
      throw std::invalid_argument("no sample of the split is tagged '" + tag + "' (its tags: " + known + ")");
    }
    if (!(f > 0) || !std::isfinite(f)) {
      char value[32];
      std::snprintf(value, sizeof value, "%g", f);
      throw std::invalid_argument("the weight of tag '" + tag + "' must be positive and finite, not " + value);
    }
    factors += f - factor[tag];
    factor[tag] = f;
  }
  std::vector<double> w(tags.size());
  // share * 1 / count: without emphasis, the arithmetic of before bit for bit, so that trainings
  // and calibrations with --weigh-tags repeat exactly.
  const double share = static_cast<double>(tags.size()) / factors;
  for (std::size_t i = 0; i < tags.size(); ++i) w[i] = share * factor.at(*tags[i]) / per_tag.at(*tags[i]);
  return w;
}

void write_graph_samples(const std::string& path, const GraphSamples& s) {
  const auto n = static_cast<hsize_t>(s.size());
  const auto k = static_cast<hsize_t>(s.N_max);
  if (s.x.size() != n * k || s.y.size() != n * k || s.t.size() != n * k || s.label.size() != n || s.split.size() != n ||
      s.scene.size() != n || s.event_index.size() != n || (!s.p.empty() && s.p.size() != n * k) ||
      (!s.noise_rate.empty() && s.noise_rate.size() != n) || s.support_counts.size() != n * s.support_windows_us.size() ||
      (!s.event_rate.empty() && s.event_rate.size() != n) || (!s.activity.empty() && s.activity.size() != 2 * n))
    throw FormatError(path, 0, "graph samples of inconsistent sizes");
  silence_hdf5_errors();
  Handle file(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose);
  if (!file.valid()) throw FormatError(path, 0, "cannot create the HDF5 file");
  Handle group_plist(H5Pcreate(H5P_GROUP_CREATE), H5Pclose);
  H5Pset_obj_track_times(group_plist.get(), false);
  Handle group(H5Gcreate2(file.get(), "samples", H5P_DEFAULT, group_plist.get(), H5P_DEFAULT), H5Gclose);
  write_array(path, group.get(), "x", H5T_NATIVE_FLOAT, s.x, n, k);
  write_array(path, group.get(), "y", H5T_NATIVE_FLOAT, s.y, n, k);
  write_array(path, group.get(), "t", H5T_NATIVE_FLOAT, s.t, n, k);
  if (!s.p.empty()) write_array(path, group.get(), "p", H5T_NATIVE_UINT8, s.p, n, k);
  write_array(path, group.get(), "nodes", H5T_NATIVE_UINT8, s.nodes, n, 0);
  write_array(path, group.get(), "label", H5T_NATIVE_UINT8, s.label, n, 0);
  write_array(path, group.get(), "split", H5T_NATIVE_UINT8, s.split, n, 0);
  write_array(path, group.get(), "scene", H5T_NATIVE_UINT16, s.scene, n, 0);
  write_array(path, group.get(), "event_index", H5T_NATIVE_UINT64, s.event_index, n, 0);
  if (!s.noise_rate.empty()) {
    write_array(path, group.get(), "noise_rate", H5T_NATIVE_FLOAT, s.noise_rate, n, 0);
    write_int_attribute(group.get(), "noise_support_us", s.noise_support_us);
    write_int_attribute(group.get(), "noise_window_us", s.noise_window_us);
  }
  if (!s.support_windows_us.empty()) {
    const auto d = static_cast<hsize_t>(s.support_windows_us.size());
    write_array(path, group.get(), "support_counts", H5T_NATIVE_UINT8, s.support_counts, n, d);
    write_array(path, group.get(), "support_windows_us", H5T_NATIVE_INT64, s.support_windows_us, d, 0);
    write_int_attribute(group.get(), "support_radius", s.support_radius);
  }
  if (!s.event_rate.empty()) write_array(path, group.get(), "event_rate", H5T_NATIVE_FLOAT, s.event_rate, n, 0);
  if (!s.activity.empty()) {
    write_array(path, group.get(), "activity", H5T_NATIVE_FLOAT, s.activity, n, 2);
    write_int_attribute(group.get(), "activity_bin_us", s.activity_bin_us);
    write_int_attribute(group.get(), "activity_floor_us", s.activity_floor_us);
  }
  write_int_attribute(group.get(), "L", s.L);
  write_int_attribute(group.get(), "T_us", s.T_us);
  write_int_attribute(group.get(), "N_max", s.N_max);
  nlohmann::json scenes = nlohmann::json::array();
  for (const auto& sc : s.scenes) scenes.push_back({{"path", sc.path}, {"tag", sc.tag}});
  const std::string text = scenes.dump();
  Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type.get(), text.size() + 1);
  Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  Handle a(H5Acreate2(group.get(), "scenes", type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (!a.valid() || H5Awrite(a.get(), type.get(), text.c_str()) < 0) throw FormatError(path, 0, "cannot write the scene list");
}

GraphSamples read_graph_samples(const std::string& path) {
  silence_hdf5_errors();
  Handle file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!file.valid()) throw FormatError(path, 0, "not a readable HDF5 file");
  Handle group(H5Gopen2(file.get(), "samples", H5P_DEFAULT), H5Gclose);
  if (!group.valid()) throw FormatError(path, 0, "no group /samples: not a graph-sample file");
  GraphSamples s;
  s.L = static_cast<int>(read_int_attribute(path, group.get(), "L"));
  s.T_us = read_int_attribute(path, group.get(), "T_us");
  s.N_max = static_cast<int>(read_int_attribute(path, group.get(), "N_max"));
  if (s.N_max < 1 || s.N_max > 64) throw FormatError(path, 0, "attribute N_max out of 1..64");
  Handle set(H5Dopen2(group.get(), "nodes", H5P_DEFAULT), H5Dclose);
  if (!set.valid()) throw FormatError(path, 0, "no dataset /samples/nodes");
  Handle space(H5Dget_space(set.get()), H5Sclose);
  hsize_t n = 0;
  H5Sget_simple_extent_dims(space.get(), &n, nullptr);
  const auto k = static_cast<hsize_t>(s.N_max);
  s.x = read_array<float>(path, group.get(), "x", H5T_NATIVE_FLOAT, n, k);
  s.y = read_array<float>(path, group.get(), "y", H5T_NATIVE_FLOAT, n, k);
  s.t = read_array<float>(path, group.get(), "t", H5T_NATIVE_FLOAT, n, k);
  if (H5Lexists(group.get(), "p", H5P_DEFAULT) > 0) s.p = read_array<std::uint8_t>(path, group.get(), "p", H5T_NATIVE_UINT8, n, k);
  s.nodes = read_array<std::uint8_t>(path, group.get(), "nodes", H5T_NATIVE_UINT8, n, 0);
  s.label = read_array<std::uint8_t>(path, group.get(), "label", H5T_NATIVE_UINT8, n, 0);
  s.split = read_array<std::uint8_t>(path, group.get(), "split", H5T_NATIVE_UINT8, n, 0);
  s.scene = read_array<std::uint16_t>(path, group.get(), "scene", H5T_NATIVE_UINT16, n, 0);
  s.event_index = read_array<std::uint64_t>(path, group.get(), "event_index", H5T_NATIVE_UINT64, n, 0);
  if (H5Lexists(group.get(), "noise_rate", H5P_DEFAULT) > 0) {
    s.noise_rate = read_array<float>(path, group.get(), "noise_rate", H5T_NATIVE_FLOAT, n, 0);
    s.noise_support_us = read_int_attribute(path, group.get(), "noise_support_us");
    s.noise_window_us = read_int_attribute(path, group.get(), "noise_window_us");
  }
  if (H5Lexists(group.get(), "support_windows_us", H5P_DEFAULT) > 0) {
    Handle windows(H5Dopen2(group.get(), "support_windows_us", H5P_DEFAULT), H5Dclose);
    Handle windows_space(H5Dget_space(windows.get()), H5Sclose);
    hsize_t d = 0;
    if (H5Sget_simple_extent_ndims(windows_space.get()) != 1 || H5Sget_simple_extent_dims(windows_space.get(), &d, nullptr) < 0 || d == 0 || d > 16)
      throw FormatError(path, 0, "/samples/support_windows_us is not a list of 1 to 16 windows");
    s.support_windows_us = read_array<std::int64_t>(path, group.get(), "support_windows_us", H5T_NATIVE_INT64, d, 0);
    s.support_counts = read_array<std::uint8_t>(path, group.get(), "support_counts", H5T_NATIVE_UINT8, n, d);
    s.support_radius = static_cast<int>(read_int_attribute(path, group.get(), "support_radius"));
  }
  if (H5Lexists(group.get(), "event_rate", H5P_DEFAULT) > 0) s.event_rate = read_array<float>(path, group.get(), "event_rate", H5T_NATIVE_FLOAT, n, 0);
  if (H5Lexists(group.get(), "activity", H5P_DEFAULT) > 0) {
    s.activity = read_array<float>(path, group.get(), "activity", H5T_NATIVE_FLOAT, n, 2);
    s.activity_bin_us = read_int_attribute(path, group.get(), "activity_bin_us");
    if (s.activity_bin_us < 1) throw FormatError(path, 0, "attribute activity_bin_us must be positive");
    if (H5Aexists(group.get(), "activity_floor_us") > 0) s.activity_floor_us = read_int_attribute(path, group.get(), "activity_floor_us");
    if (s.activity_floor_us < 0) throw FormatError(path, 0, "attribute activity_floor_us must not be negative");
  }
  Handle a(H5Aopen(group.get(), "scenes", H5P_DEFAULT), H5Aclose);
  if (!a.valid()) throw FormatError(path, 0, "no attribute /samples scenes");
  Handle type(H5Aget_type(a.get()), H5Tclose);
  std::string text(H5Tget_size(type.get()), '\0');
  if (H5Aread(a.get(), type.get(), text.data()) < 0) throw FormatError(path, 0, "cannot read the scene list");
  text.resize(text.find('\0') == std::string::npos ? text.size() : text.find('\0'));
  try {
    for (const auto& sc : nlohmann::json::parse(text)) s.scenes.push_back({sc.at("path").get<std::string>(), sc.at("tag").get<std::string>()});
  } catch (const std::exception& e) {
    throw FormatError(path, 0, std::string("the scene list is not valid JSON: ") + e.what());
  }
  for (const auto sc : s.scene)
    if (sc >= s.scenes.size()) throw FormatError(path, 0, "a sample names scene " + std::to_string(sc) + " of " + std::to_string(s.scenes.size()));
  return s;
}

}  // namespace evd
