// MATLAB .mat struct of columns (formats.md §10): ED-KoGTL (x, y, t, label) and DOMEL
// (X, Y, Time, Polarity, Label), read with libmatio (v5 and v7.3). MAT files are not streamable:
// libmatio loads a variable whole, so this reader holds the columns (about 40 bytes per event).
#include <matio.h>

#include <cctype>
#include <cmath>
#include <spdlog/spdlog.h>

#include "io/detail/formats.hpp"
#include "io/detail/mat5_guard.hpp"
#include "io/detail/reader_base.hpp"

namespace evd::detail {
namespace {

struct MatVarDeleter {
  void operator()(matvar_t* v) const { Mat_VarFree(v); }
};
struct MatFileCloser {
  void operator()(mat_t* m) const { Mat_Close(m); }
};
using MatVar = std::unique_ptr<matvar_t, MatVarDeleter>;
using MatFile = std::unique_ptr<mat_t, MatFileCloser>;

bool is_integer_class(matio_classes c) { return c >= MAT_C_INT8 && c <= MAT_C_UINT64; }

double element(const matvar_t* v, std::size_t i) {
  switch (v->data_type) {
    case MAT_T_DOUBLE: return static_cast<const double*>(v->data)[i];
    case MAT_T_SINGLE: return static_cast<const float*>(v->data)[i];
    case MAT_T_INT8: return static_cast<const std::int8_t*>(v->data)[i];
    case MAT_T_UINT8: return static_cast<const std::uint8_t*>(v->data)[i];
    case MAT_T_INT16: return static_cast<const std::int16_t*>(v->data)[i];
    case MAT_T_UINT16: return static_cast<const std::uint16_t*>(v->data)[i];
    case MAT_T_INT32: return static_cast<const std::int32_t*>(v->data)[i];
    case MAT_T_UINT32: return static_cast<const std::uint32_t*>(v->data)[i];
    case MAT_T_INT64: return static_cast<double>(static_cast<const std::int64_t*>(v->data)[i]);
    case MAT_T_UINT64: return static_cast<double>(static_cast<const std::uint64_t*>(v->data)[i]);
    default: return 0;
  }
}

std::int64_t int_element(const matvar_t* v, std::size_t i) {
  if (v->data_type == MAT_T_INT64) return static_cast<const std::int64_t*>(v->data)[i];
  if (v->data_type == MAT_T_UINT64) return static_cast<std::int64_t>(static_cast<const std::uint64_t*>(v->data)[i]);
  return std::llround(element(v, i));
}

bool numeric(const matvar_t* v) {
  return v && v->data && !v->isComplex && v->class_type >= MAT_C_DOUBLE && v->class_type <= MAT_C_UINT64 &&
         v->data_type != MAT_T_UNKNOWN;
}

std::size_t element_count(const matvar_t* v) {
  std::size_t n = 1;
  for (int d = 0; d < v->rank; ++d) n *= v->dims[d];
  return n;
}

class MatReader final : public ReaderBase {
 public:
  MatReader(const std::string& path, const ReaderOptions& options) : ReaderBase(path, Format::mat, options) {
    check_mat5_sizes(path);
    file_ = MatFile(Mat_Open(path.c_str(), MAT_ACC_RDONLY));
    if (!file_) fail(0, "libmatio cannot open it as a MAT file (v5 or v7.3)");
    if (FILE* f = std::fopen(path.c_str(), "rb")) {
      std::fseek(f, 0, SEEK_END);
      file_size_ = static_cast<std::uint64_t>(std::ftell(f));
      std::fclose(f);
    }
    // Look at shapes first: libmatio allocates what a header declares, and a corrupt header can
    // declare terabytes. zlib cannot expand more than about 1032:1, so more than that is a lie.
    std::string name;
    while (matvar_t* info = Mat_VarReadNextInfo(file_.get())) {
      MatVar guard(info);
      if (info->class_type != MAT_C_STRUCT || !info->name) continue;
      const unsigned fields = Mat_VarGetNumberOfFields(info);
      long double declared = 0;
      for (unsigned i = 0; i < fields; ++i) {
        const matvar_t* f = Mat_VarGetStructFieldByIndex(info, i, 0);
        if (!f) continue;
        long double elements = 1;
        for (int d = 0; d < f->rank && f->dims; ++d) elements *= static_cast<long double>(f->dims[d]);
        declared += elements * 8;
      }
      if (declared > 1100.0L * static_cast<long double>(file_size_) + 65536)
        fail(0, "struct '" + std::string(info->name) + "' declares more data than a file of " + std::to_string(file_size_) +
                    " bytes can hold");
      name = info->name;
      break;
    }
    if (name.empty()) fail(0, "no struct variable (expected one with fields x/X, y/Y, t/Time, [p/Polarity], [label/Label])");
    var_ = MatVar(Mat_VarRead(file_.get(), name.c_str()));
    if (!var_) fail(0, "libmatio cannot read struct '" + name + "'");
    x_ = field({"x"}, true);
    y_ = field({"y"}, true);
    t_ = field({"t", "time", "ts", "timestamp"}, true);
    p_ = field({"p", "polarity", "pol"}, false);
    label_ = field({"label"}, false);
    count_ = element_count(x_);
    for (const matvar_t* f : {y_, t_, p_, label_})
      if (f && element_count(f) != count_)
        fail(0, "struct '" + std::string(var_->name ? var_->name : "") + "' has columns of unequal length");
    has_labels_ = label_ != nullptr;
    choose_time_unit(options.time_unit);
    Geometry g;
    if (const matvar_t* w = field({"width"}, false); w && element_count(w) == 1) g.width = static_cast<int>(int_element(w, 0));
    if (const matvar_t* h = field({"height"}, false); h && element_count(h) == 1) g.height = static_cast<int>(int_element(h, 0));
    settle_geometry(g, "the struct (no width and height fields)");
    index_base_ = options.mat_index_base;
  }

  std::uint64_t bytes_read() const override {
    return count_ ? static_cast<std::uint64_t>(static_cast<double>(file_size_) * static_cast<double>(next_) / static_cast<double>(count_)) : 0;
  }

 private:
  const matvar_t* field(std::initializer_list<const char*> aliases, bool required) {
    const unsigned n = Mat_VarGetNumberOfFields(var_.get());
    char* const* names = Mat_VarGetStructFieldnames(var_.get());
    for (const char* alias : aliases) {
      for (unsigned i = 0; names && i < n; ++i) {
        if (!names[i]) continue;
        std::string name = names[i];
        for (auto& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
        if (name != alias) continue;
        const matvar_t* f = Mat_VarGetStructFieldByIndex(var_.get(), i, 0);
        if (!numeric(f)) fail(0, "field '" + std::string(names[i]) + "' is not a real numeric array");
        return f;
      }
    }
    if (required) fail(0, std::string("struct has no field '") + *aliases.begin() + "' (or an alias of it)");
    return nullptr;
  }

  void choose_time_unit(TimeUnit unit) {
    if (unit == TimeUnit::automatic) {
      if (is_integer_class(t_->class_type)) {
        unit = TimeUnit::microseconds;
      } else if (count_ > 0) {
        const double span = element(t_, count_ - 1) - element(t_, 0);
        if (span < 1e3) unit = TimeUnit::seconds;
        else if (span > 1e5) unit = TimeUnit::microseconds;
        else fail(0, "time span " + std::to_string(span) + " does not tell seconds from microseconds; pass --time-unit");
      }
      spdlog::debug("{}: time read as {}", path_, unit == TimeUnit::seconds ? "seconds" : "microseconds");
    }
    seconds_ = unit == TimeUnit::seconds;
  }

  void decode(EventChunk& out, std::size_t max_events) override {
    const std::size_t end = std::min(count_, next_ + max_events);
    for (; next_ < end; ++next_) {
      const std::int64_t t = seconds_ ? std::llround(element(t_, next_) * 1e6) : int_element(t_, next_);
      const int x = static_cast<int>(int_element(x_, next_)) - index_base_;
      const int y = static_cast<int>(int_element(y_, next_)) - index_base_;
      const int p = p_ ? static_cast<int>(int_element(p_, next_)) > 0 : 1;
      if (label_) admit(out, t, x, y, p, int_element(label_, next_) != 0);
      else admit(out, t, x, y, p);
    }
    if (next_ >= count_) finished_ = true;
  }

  MatFile file_;
  MatVar var_;
  const matvar_t *x_ = nullptr, *y_ = nullptr, *t_ = nullptr, *p_ = nullptr, *label_ = nullptr;
  std::size_t count_ = 0;
  std::size_t next_ = 0;
  bool seconds_ = false;
  int index_base_ = 0;
};

// MAT v5 cannot be appended to, so the columns are gathered and written at close().
class MatWriter final : public EventWriter {
 public:
  MatWriter(const std::string& path, const WriterOptions& options)
      : path_(path), geometry_(options.geometry), write_labels_(options.write_labels) {}

  void write(const EventChunk& chunk) override {
    if (events_written_ == 0 && !chunk.empty()) labels_ = write_labels_ && chunk.has_labels();
    for (std::size_t i = 0; i < chunk.size(); ++i) {
      const Event& e = chunk.events[i];
      x_.push_back(e.x);
      y_.push_back(e.y);
      t_.push_back(e.t);
      p_.push_back(e.p != 0);
      if (labels_) label_.push_back(chunk.has_labels() ? static_cast<std::uint8_t>(chunk.labels[i] != 0) : std::uint8_t{kReal});
      ++events_written_;
    }
  }

  void close() override {
    if (closed_) return;
    closed_ = true;
    MatFile file(Mat_CreateVer(path_.c_str(), nullptr, MAT_FT_MAT5));
    if (!file) throw FormatError(path_, 0, "cannot create MAT file");
    const char* fields[] = {"x", "y", "t", "p", "label", "width", "height", nullptr};
    if (!labels_) {
      fields[4] = "width";
      fields[5] = "height";
      fields[6] = nullptr;
    }
    size_t one[2] = {1, 1};
    MatVar s(Mat_VarCreateStruct2("events", 2, one, fields));
    size_t dims[2] = {x_.size(), 1};
    auto set = [&](const char* name, matio_classes c, matio_types t, void* data, size_t* d) {
      matvar_t* f = Mat_VarCreate(nullptr, c, t, 2, d, data, 0);  // copies the data
      Mat_VarSetStructFieldByName(s.get(), name, 0, f);
    };
    std::int32_t width = geometry_.width, height = geometry_.height;
    set("x", MAT_C_UINT16, MAT_T_UINT16, x_.data(), dims);
    set("y", MAT_C_UINT16, MAT_T_UINT16, y_.data(), dims);
    set("t", MAT_C_INT64, MAT_T_INT64, t_.data(), dims);
    set("p", MAT_C_UINT8, MAT_T_UINT8, p_.data(), dims);
    if (labels_) set("label", MAT_C_UINT8, MAT_T_UINT8, label_.data(), dims);
    set("width", MAT_C_INT32, MAT_T_INT32, &width, one);
    set("height", MAT_C_INT32, MAT_T_INT32, &height, one);
    for (std::size_t i = 0; i < x_.size(); ++i)
      if (!geometry_.contains(x_[i], y_[i]))
        throw FormatError(path_, i, "event lies outside the geometry " + geometry_.to_string(), "event index");
    if (Mat_VarWrite(file.get(), s.get(), MAT_COMPRESSION_ZLIB) != 0) throw FormatError(path_, 0, "libmatio failed to write");
  }

 private:
  std::string path_;
  Geometry geometry_;
  bool write_labels_;
  bool labels_ = false;
  bool closed_ = false;
  std::vector<std::uint16_t> x_, y_;
  std::vector<std::int64_t> t_;
  std::vector<std::uint8_t> p_, label_;
};

}  // namespace

std::unique_ptr<EventReader> make_mat_reader(const std::string& path, const ReaderOptions& options) {
  return std::make_unique<MatReader>(path, options);
}
std::unique_ptr<EventWriter> make_mat_writer(const std::string& path, const WriterOptions& options) {
  return std::make_unique<MatWriter>(path, options);
}

}  // namespace evd::detail
