#include "model/safetensors.hpp"

#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>

namespace evd {

std::int64_t Tensor::elements() const {
  std::int64_t n = 1;
  for (auto d : shape) n *= d;
  return n;
}

TensorFile read_safetensors(const std::string& path) {
  const auto fail = [&](const std::string& why) -> ModelError { return ModelError(path + ": " + why); };
  std::ifstream in(path, std::ios::binary);
  if (!in) throw fail("cannot open the model file");
  in.seekg(0, std::ios::end);
  const auto size = static_cast<std::uint64_t>(in.tellg());
  in.seekg(0);
  if (size < 8) throw fail("truncated: " + std::to_string(size) + " bytes, no header length");
  unsigned char len_bytes[8];
  in.read(reinterpret_cast<char*>(len_bytes), 8);
  std::uint64_t header_len = 0;
  for (int i = 7; i >= 0; --i) header_len = (header_len << 8) | len_bytes[i];
  if (header_len > size - 8) throw fail("header length " + std::to_string(header_len) + " runs past the end of the file");
  std::string header(header_len, '\0');
  in.read(header.data(), static_cast<std::streamsize>(header_len));
  const std::uint64_t data_start = 8 + header_len;
  const std::uint64_t data_size = size - data_start;
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(header);
  } catch (const nlohmann::json::exception& e) {
    throw fail(std::string("header is not valid JSON: ") + e.what());
  }
  if (!j.is_object()) throw fail("header is not a JSON object");
  TensorFile file;
  std::vector<char> data(data_size);
  in.read(data.data(), static_cast<std::streamsize>(data_size));
  for (const auto& [name, value] : j.items()) {
    if (name == "__metadata__") {
      if (!value.is_object()) throw fail("__metadata__ is not an object");
      for (const auto& [k, v] : value.items()) {
        if (!v.is_string()) throw fail("metadata '" + k + "' is not a string");
        file.metadata[k] = v.get<std::string>();
      }
      continue;
    }
    try {
      const std::string dtype = value.at("dtype").get<std::string>();
      if (dtype != "F32") throw fail("tensor '" + name + "' has dtype " + dtype + ", not F32");
      Tensor t;
      t.shape = value.at("shape").get<std::vector<std::int64_t>>();
      const auto offsets = value.at("data_offsets").get<std::vector<std::uint64_t>>();
      for (auto d : t.shape)
        if (d < 0 || d > (1 << 24)) throw fail("tensor '" + name + "' has a bad dimension " + std::to_string(d));
      if (offsets.size() != 2 || offsets[0] > offsets[1] || offsets[1] > data_size)
        throw fail("tensor '" + name + "' has data offsets outside the " + std::to_string(data_size) + " data bytes (truncated file?)");
      if (offsets[1] - offsets[0] != static_cast<std::uint64_t>(t.elements()) * 4)
        throw fail("tensor '" + name + "' holds " + std::to_string(offsets[1] - offsets[0]) + " bytes, its shape needs " +
                   std::to_string(t.elements() * 4));
      t.data.resize(static_cast<std::size_t>(t.elements()));
      for (std::size_t i = 0; i < t.data.size(); ++i) {
        const auto* b = reinterpret_cast<const unsigned char*>(data.data() + offsets[0] + 4 * i);
        const std::uint32_t bits = b[0] | (b[1] << 8) | (b[2] << 16) | (std::uint32_t(b[3]) << 24);
        std::memcpy(&t.data[i], &bits, 4);
      }
      file.tensors.emplace(name, std::move(t));
    } catch (const nlohmann::json::exception& e) {
      throw fail("tensor '" + name + "' entry is malformed: " + e.what());
    }
  }
  return file;
}

void write_safetensors(const std::string& path, const TensorFile& file) {
  nlohmann::json j = nlohmann::json::object();
  if (!file.metadata.empty()) j["__metadata__"] = file.metadata;
  std::uint64_t offset = 0;
  for (const auto& [name, t] : file.tensors) {
    const std::uint64_t bytes = t.data.size() * 4;
    j[name] = {{"dtype", "F32"}, {"shape", t.shape}, {"data_offsets", {offset, offset + bytes}}};
    offset += bytes;
  }
  std::string header = j.dump();
  while ((header.size() + 8) % 8) header.push_back(' ');  // align the data, as the reference writer does
  std::ofstream out(path, std::ios::binary);
  if (!out) throw ModelError(path + ": cannot create the model file");
  unsigned char len[8];
  for (int i = 0; i < 8; ++i) len[i] = static_cast<unsigned char>(static_cast<std::uint64_t>(header.size()) >> (8 * i));
  out.write(reinterpret_cast<const char*>(len), 8);
  out.write(header.data(), static_cast<std::streamsize>(header.size()));
  for (const auto& [name, t] : file.tensors)
    for (float v : t.data) {
      std::uint32_t bits;
      std::memcpy(&bits, &v, 4);
      const unsigned char b[4] = {static_cast<unsigned char>(bits), static_cast<unsigned char>(bits >> 8),
                                  static_cast<unsigned char>(bits >> 16), static_cast<unsigned char>(bits >> 24)};
      out.write(reinterpret_cast<const char*>(b), 4);
    }
  if (!out) throw ModelError(path + ": write failed");
}

}  // namespace evd
