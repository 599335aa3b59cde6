// safetensors files: an 8-byte little-endian header length, a JSON header giving each tensor's
// dtype, shape and byte range, then the data. Only float32 tensors are read and written.
#pragma once

#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include <evdenoise/model_error.hpp>

namespace evd {

struct Tensor {
  std::vector<std::int64_t> shape;
  std::vector<float> data;
  std::int64_t elements() const;
};

struct TensorFile {
  std::map<std::string, Tensor> tensors;
  std::map<std::string, std::string> metadata;  // "__metadata__", string values
};

// Throws ModelError on truncation, bad JSON, a dtype other than F32, byte ranges that overlap the
// header, run past the end or do not match the shape.
TensorFile read_safetensors(const std::string& path);
void write_safetensors(const std::string& path, const TensorFile& file);

}  // namespace evd
