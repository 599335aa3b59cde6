// The Python module's native part (evdenoise._evdenoise): numpy structured arrays of events in
// and out of the readers, the writers and the Denoiser. The pure-Python package around it
// (evdenoise/__init__.py) documents the API.
//
// Events arrive in whatever layout the caller has (tonic's t, x, y, p; Metavision's EventCD x, y,
// p, t; any field order and integer widths). An array whose layout is the library's Event (t int64
// at 0, x and y 16-bit at 8 and 10, p uint8 at 12, 16 bytes) is used in place; any other is
// gathered field by field. Arrays are checked before anything is pushed (fields, geometry, time
// order), so a refused array leaves the denoiser as it was. The GIL is released while the library
// works.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

#include <evdenoise/denoiser.hpp>
#include <evdenoise/error.hpp>
#include <evdenoise/event_filter.hpp>
#include <evdenoise/reader.hpp>
#include <evdenoise/writer.hpp>

namespace py = pybind11;

namespace {

using evd::Decision;
using evd::Event;
using evd::Geometry;

// The dtype read() returns: the Event's own bytes, the label (when the file has labels) in the
// first of its spare bytes, so that the array goes back into the library without a copy.
// A path as Python gives it: str, pathlib.Path, anything os.fspath() takes.
std::string path_of(const py::object& path) {
  return py::str(py::module_::import("os").attr("fspath")(path)).cast<std::string>();
}

py::dtype event_dtype(bool with_label) {
  py::list names, formats, offsets;
  for (const char* n : {"t", "x", "y", "p"}) names.append(n);
  for (const char* f : {"<i8", "<u2", "<u2", "u1"}) formats.append(f);
  for (int o : {0, 8, 10, 12}) offsets.append(o);
  if (with_label) {
    names.append("label");
    formats.append("u1");
    offsets.append(13);
  }
  py::dict spec;
  spec["names"] = names;
  spec["formats"] = formats;
  spec["offsets"] = offsets;
  spec["itemsize"] = 16;
  return py::dtype::from_args(spec);
}

struct Field {
  std::ptrdiff_t offset = 0;
  int size = 0;
  char kind = 0;  // 'i', 'u' or 'b'
};

Field find_field(const py::dtype& dtype, const char* name, bool required) {
  const py::dict fields = dtype.attr("fields");
  if (!fields.contains(name)) {
    if (!required) return {};
    std::string have;
    for (const auto& item : fields) have += (have.empty() ? "" : ", ") + py::str(item.first).cast<std::string>();
    throw std::invalid_argument(std::string("events have no field '") + name + "' (fields: " + have +
                                "); expected t, x, y, p in any order");
  }
  const py::tuple entry = fields[name];
  const py::dtype type = entry[0].cast<py::dtype>();
  const char kind = type.kind();
  const char order = type.attr("byteorder").cast<std::string>()[0];
  if (kind != 'i' && kind != 'u' && kind != 'b')
    throw std::invalid_argument(std::string("field '") + name + "' is " + py::str(py::handle(type)).cast<std::string>() +
                                "; events need integer fields (t in microseconds)");
  if (order == '>') throw std::invalid_argument(std::string("field '") + name + "' is big-endian; convert it with .astype()");
  return {entry[1].cast<std::ptrdiff_t>(), static_cast<int>(type.itemsize()), kind};
}

std::int64_t load(const char* p, const Field& f) {
  switch (f.size) {
    case 1: return f.kind == 'i' ? std::int64_t{*reinterpret_cast<const std::int8_t*>(p)} : std::int64_t{*reinterpret_cast<const std::uint8_t*>(p)};
    case 2: { std::int16_t s; std::uint16_t u; std::memcpy(&s, p, 2); std::memcpy(&u, p, 2); return f.kind == 'i' ? s : u; }
    case 4: { std::int32_t s; std::uint32_t u; std::memcpy(&s, p, 4); std::memcpy(&u, p, 4); return f.kind == 'i' ? s : u; }
    default: { std::int64_t s; std::memcpy(&s, p, 8); return s; }
  }
}

// A checked view of the caller's events: in place when the layout is the library's, else gathered.
class EventsView {
 public:
  // `last_t`: the time of the last event already pushed (a stream continues across calls).
  EventsView(const py::object& object, const Geometry& g, std::int64_t last_t) {
    array_ = py::array::ensure(object);
    if (!array_) throw std::invalid_argument("events must be a numpy structured array");
    if (array_.ndim() != 1) throw std::invalid_argument("events must be a one-dimensional array, not " + std::to_string(array_.ndim()) + "-dimensional");
    const py::dtype dtype = array_.dtype();
    if (dtype.attr("fields").is_none())
      throw std::invalid_argument("events must be a structured array with fields t, x, y, p; got dtype " + py::str(py::handle(dtype)).cast<std::string>());
    const Field t = find_field(dtype, "t", true), x = find_field(dtype, "x", true), y = find_field(dtype, "y", true), p = find_field(dtype, "p", true);
    const std::size_t n = static_cast<std::size_t>(array_.shape(0));
    const std::ptrdiff_t stride = n > 1 ? array_.strides(0) : dtype.itemsize();
    const char* base = static_cast<const char*>(array_.data());
    in_place_ = dtype.itemsize() == 16 && stride == 16 && t.offset == 0 && t.size == 8 && t.kind == 'i' && x.offset == 8 && x.size == 2 &&
                y.offset == 10 && y.size == 2 && p.offset == 12 && p.size == 1 && (p.kind == 'u' || p.kind == 'b') &&
                reinterpret_cast<std::uintptr_t>(base) % alignof(Event) == 0;
    py::gil_scoped_release unlocked;
    if (!in_place_) copy_.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      const char* e = base + static_cast<std::ptrdiff_t>(i) * stride;
      const std::int64_t ti = load(e + t.offset, t), xi = load(e + x.offset, x), yi = load(e + y.offset, y), pi = load(e + p.offset, p);
      if (xi < 0 || yi < 0 || xi >= g.width || yi >= g.height)
        throw std::invalid_argument("event " + std::to_string(i) + ": x = " + std::to_string(xi) + ", y = " + std::to_string(yi) +
                                    " is outside the " + g.to_string() + " geometry");
      if (ti < last_t)
        throw std::invalid_argument("event " + std::to_string(i) + ": t = " + std::to_string(ti) + " us is before the previous event's " +
                                    std::to_string(last_t) + " us; events must be in time order");
      last_t = ti;
      if (in_place_ && pi > 1) {  // a polarity byte of 2..255: gather the rest normalised
        in_place_ = false;
        copy_.resize(n);
        std::memcpy(copy_.data(), base, i * sizeof(Event));
        for (std::size_t k = 0; k < i; ++k) copy_[k].reserved[0] = copy_[k].reserved[1] = copy_[k].reserved[2] = 0;
      }
      if (!in_place_) copy_[i] = Event{ti, static_cast<std::int16_t>(xi), static_cast<std::int16_t>(yi), static_cast<std::uint8_t>(pi > 0 ? 1 : 0)};
    }
    last_t_ = last_t;
    events_ = in_place_ ? std::span<const Event>(reinterpret_cast<const Event*>(base), n) : std::span<const Event>(copy_);
  }

  std::span<const Event> events() const { return events_; }
  const py::array& array() const { return array_; }
  std::int64_t last_t() const { return last_t_; }
  bool in_place() const { return in_place_; }

 private:
  py::array array_;  // keeps the caller's buffer alive while the view is used
  std::vector<Event> copy_;
  std::span<const Event> events_;
  std::int64_t last_t_ = 0;
  bool in_place_ = false;
};

Geometry to_geometry(const py::object& value) {
  if (py::isinstance<py::str>(value)) return evd::parse_geometry(value.cast<std::string>());
  const auto wh = value.cast<std::pair<int, int>>();
  if (wh.first <= 0 || wh.second <= 0) throw std::invalid_argument("geometry must be positive, not " + std::to_string(wh.first) + "x" + std::to_string(wh.second));
  return {wh.first, wh.second};
}

evd::ReaderOptions reader_options(const py::kwargs& options) {
  evd::ReaderOptions r;
  for (const auto& item : options) {
    const std::string key = py::str(item.first);
    const py::object value = py::reinterpret_borrow<py::object>(item.second);
    if (value.is_none()) continue;
    if (key == "geometry") {
      r.geometry = to_geometry(value);
    } else if (key == "format") {
      const auto f = evd::parse_format(value.cast<std::string>());
      if (!f) throw std::invalid_argument("unknown format '" + value.cast<std::string>() + "'");
      r.format = *f;
    } else if (key == "time_unit") {
      const auto u = value.cast<std::string>();
      if (u == "s" || u == "seconds") r.time_unit = evd::TimeUnit::seconds;
      else if (u == "us" || u == "microseconds") r.time_unit = evd::TimeUnit::microseconds;
      else if (u != "auto") throw std::invalid_argument("time_unit must be 'auto', 's' or 'us', not '" + u + "'");
    } else if (key == "backwards") {
      const auto b = value.cast<std::string>();
      if (b == "clamp") r.backwards = evd::BackwardsPolicy::clamp;
      else if (b == "drop") r.backwards = evd::BackwardsPolicy::drop;
      else if (b == "fail") r.backwards = evd::BackwardsPolicy::fail;
      else throw std::invalid_argument("backwards must be 'clamp', 'drop' or 'fail', not '" + b + "'");
    } else if (key == "aedat4_stream") {
      r.aedat4_stream = value.cast<std::string>();
    } else if (key == "mat_index_base") {
      r.mat_index_base = value.cast<int>();
    } else {
      throw std::invalid_argument("unknown reader option '" + key + "' (geometry, format, time_unit, backwards, aedat4_stream, mat_index_base)");
    }
  }
  return r;
}

py::array to_array(const evd::EventChunk& chunk, bool with_label) {
  py::array out(event_dtype(with_label), std::vector<py::ssize_t>{static_cast<py::ssize_t>(chunk.events.size())});
  auto* bytes = static_cast<char*>(out.mutable_data());
  if (chunk.events.empty()) return out;  // memcpy from an empty vector's null data is undefined
  std::memcpy(bytes, chunk.events.data(), chunk.events.size() * sizeof(Event));
  for (std::size_t i = 0; i < chunk.events.size(); ++i) {
    bytes[i * sizeof(Event) + 13] = static_cast<char>(with_label && i < chunk.labels.size() ? chunk.labels[i] : 0);
    bytes[i * sizeof(Event) + 14] = bytes[i * sizeof(Event) + 15] = 0;
  }
  return out;
}

py::handle format_error_type;  // the module's FormatError, alive as long as the module

py::array read_events(const py::object& file, const py::kwargs& options) {
  const std::string path = path_of(file);
  const evd::ReaderOptions r = reader_options(options);
  evd::EventChunk all;
  bool labels = false;
  try {
    py::gil_scoped_release unlocked;
    auto reader = evd::open_reader(path, r);
    labels = reader->has_labels();
    for (evd::EventChunk chunk; reader->read(chunk);) all.append(chunk);
  } catch (const evd::FormatError& e) {
    // The events before the fault are not lost: they ride on the exception.
    py::object error = format_error_type(e.what());
    error.attr("file") = e.file();
    error.attr("offset") = e.offset();
    error.attr("events") = to_array(all, all.has_labels());
    PyErr_SetObject(format_error_type.ptr(), error.ptr());
    throw py::error_already_set();
  }
  return to_array(all, labels && all.has_labels());
}

py::tuple read_geometry(const py::object& file, const py::kwargs& options) {
  auto reader = evd::open_reader(path_of(file), reader_options(options));
  return py::make_tuple(reader->geometry().width, reader->geometry().height);
}

void write_events(const py::object& file, const py::object& events, const py::object& geometry, const py::object& format) {
  Geometry g{32767, 32767};
  if (!geometry.is_none()) g = to_geometry(geometry);
  const EventsView view(events, g, std::numeric_limits<std::int64_t>::min());
  const py::array& array = view.array();
  evd::EventChunk chunk;
  chunk.events.assign(view.events().begin(), view.events().end());
  const py::dtype dtype = array.dtype();
  if (const Field label = find_field(dtype, "label", false); label.size > 0) {
    const char* base = static_cast<const char*>(array.data());
    for (py::ssize_t i = 0; i < array.shape(0); ++i)
      chunk.labels.push_back(static_cast<std::uint8_t>(load(base + i * array.strides(0) + label.offset, label) ? 1 : 0));
  }
  if (geometry.is_none()) {  // the smallest sensor that holds every event
    g = {1, 1};
    for (const Event& e : chunk.events) g = {std::max(g.width, e.x + 1), std::max(g.height, e.y + 1)};
  }
  const std::string path = path_of(file);
  evd::WriterOptions w;
  w.geometry = g;
  if (!format.is_none()) {
    const auto f = evd::parse_format(format.cast<std::string>());
    if (!f) throw std::invalid_argument("unknown format '" + format.cast<std::string>() + "'");
    w.format = *f;
  }
  py::gil_scoped_release unlocked;
  auto writer = evd::open_writer(path, w);
  writer->write(chunk);
  writer->close();
}

py::tuple decisions_to_arrays(const std::vector<Decision>& decisions) {
  py::array_t<bool> keep(static_cast<py::ssize_t>(decisions.size()));
  py::array_t<float> score(static_cast<py::ssize_t>(decisions.size()));
  auto k = keep.mutable_unchecked<1>();
  auto s = score.mutable_unchecked<1>();
  for (std::size_t i = 0; i < decisions.size(); ++i) {
    k(static_cast<py::ssize_t>(i)) = decisions[i].keep != 0;
    s(static_cast<py::ssize_t>(i)) = decisions[i].score;
  }
  return py::make_tuple(keep, score);
}

class PyDenoiser {
 public:
  PyDenoiser(int width, int height, std::optional<std::string> model, std::optional<std::string> filter, const std::string& mode,
             std::size_t batch, int threads, std::optional<float> threshold) {
    if (width <= 0 || height <= 0) throw std::invalid_argument("width and height must be positive, not " + std::to_string(width) + "x" + std::to_string(height));
    if (model && filter) throw std::invalid_argument("give a model or a filter, not both");
    if (mode != "batch" && mode != "sequential") throw std::invalid_argument("mode must be 'batch' or 'sequential', not '" + mode + "'");
    if (batch == 0) throw std::invalid_argument("batch must be at least 1");
    if (threads < 1) throw std::invalid_argument("threads must be at least 1");
    evd::DenoiserConfig config;
    config.geometry = {width, height};
    config.mode = mode == "batch" ? evd::Mode::batch : evd::Mode::sequential;
    config.batch_size = batch;
    config.threads = threads;
    if (threshold) {
      if (*threshold < 0.f || *threshold > 1.f) throw std::invalid_argument("threshold must be in [0, 1]");
      config.threshold = *threshold;
    }
    if (filter) denoiser_ = std::make_unique<evd::Denoiser>(evd::make_filter(*filter, config.geometry), config);
    else denoiser_ = std::make_unique<evd::Denoiser>(evd::load_model(model ? *model : evd::shipped_model_path()), config);
  }

  void push(const py::object& events) {
    const EventsView view(events, denoiser_->config().geometry, last_t_);
    {
      py::gil_scoped_release unlocked;
      denoiser_->push(view.events());
    }
    last_t_ = view.last_t();
    pushed_ += view.events().size();
  }

  py::tuple pull() {
    std::vector<Decision> decisions;
    {
      py::gil_scoped_release unlocked;
      denoiser_->pull(decisions);
    }
    pulled_ += decisions.size();
    return decisions_to_arrays(decisions);
  }

  void flush() {
    py::gil_scoped_release unlocked;
    denoiser_->flush();
  }

  py::tuple decide(const py::object& events) {
    if (pushed_ != pulled_)
      throw std::logic_error("decide() with " + std::to_string(pushed_ - pulled_) + " pushed events not yet pulled: flush() and pull() them first");
    push(events);
    flush();
    return pull();
  }

  py::dict counts() const {
    const evd::DenoiserCounts c = denoiser_->counts();
    py::dict d;
    d["in"] = c.in;
    d["kept"] = c.kept;
    d["removed"] = c.removed;
    d["invalid"] = c.invalid;
    d["clamped"] = c.clamped;
    return d;
  }

 private:
  std::unique_ptr<evd::Denoiser> denoiser_;
  std::int64_t last_t_ = std::numeric_limits<std::int64_t>::min();
  std::uint64_t pushed_ = 0, pulled_ = 0;
};

}  // namespace

PYBIND11_MODULE(_evdenoise, m) {
  m.doc() = "evdenoise's native part; use the package evdenoise";
  format_error_type = py::register_exception<evd::FormatError>(m, "FormatError", PyExc_ValueError);
  py::register_exception<evd::ModelError>(m, "ModelError", PyExc_ValueError);

  m.attr("EVENT_DTYPE") = event_dtype(false);
  m.attr("LABELLED_EVENT_DTYPE") = event_dtype(true);
  m.def("read", &read_events, py::arg("path"));
  m.def("geometry", &read_geometry, py::arg("path"));
  m.def("write", &write_events, py::arg("path"), py::arg("events"), py::arg("geometry") = py::none(), py::arg("format") = py::none());
  m.def("shipped_model_path", &evd::shipped_model_path);
  // For the tests: whether an array would be used in place (true) or gathered.
  m.def("_in_place", [](const py::object& events, int width, int height) {
    return EventsView(events, {width, height}, std::numeric_limits<std::int64_t>::min()).in_place();
  });

  py::class_<PyDenoiser>(m, "Denoiser")
      .def(py::init<int, int, std::optional<std::string>, std::optional<std::string>, const std::string&, std::size_t, int, std::optional<float>>(),
           py::arg("width"), py::arg("height"), py::arg("model") = py::none(), py::arg("filter") = py::none(), py::arg("mode") = "batch",
           py::arg("batch") = 256, py::arg("threads") = 2, py::arg("threshold") = py::none())
      .def("decide", &PyDenoiser::decide, py::arg("events"))
      .def("push", &PyDenoiser::push, py::arg("events"))
      .def("pull", &PyDenoiser::pull)
      .def("flush", &PyDenoiser::flush)
      .def_property_readonly("counts", &PyDenoiser::counts);
}
