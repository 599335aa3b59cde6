// A bad model file gives a clear ModelError, never a crash: missing or misnamed tensor, wrong
// shape, NaN, truncation, bad metadata. And save -> load keeps every weight.
#include <gtest/gtest.h>

#include <cmath>

#include "model/gnn_transformer.hpp"
#include "tests/support.hpp"

namespace evd {
namespace {

TensorFile good_file() {
  ModelSpec spec;
  return GnnTransformer::random(spec, 1).tensors();
}

std::string error_of(const TensorFile& f) {
  test::ScratchDir dir;
  const std::string path = dir.file("m.safetensors");
  write_safetensors(path, f);
  try {
    GnnTransformer::load(path);
  } catch (const ModelError& e) {
    return e.what();
  }
  return "";
}

TEST(ModelFile, SaveThenLoadKeepsEveryWeight) {
  for (const int width : {0, 16}) {
    test::ScratchDir dir;
    ModelSpec spec;
    spec.quantities = 4;
    spec.layers = 3;
    spec.polarity = width > 0;
    spec.embedding = width;
    const GnnTransformer m = GnnTransformer::random(spec, 9);
    m.save(dir.file("m.safetensors"));
    const GnnTransformer back = GnnTransformer::load(dir.file("m.safetensors"));
    EXPECT_EQ(back.spec().quantities, 4);
    EXPECT_EQ(back.spec().layers, 3);
    EXPECT_EQ(back.spec().polarity, width > 0);
    EXPECT_EQ(back.spec().embedding, width);
    EXPECT_EQ(back.spec().width(), width > 0 ? 16 : 4);
    for (const auto& [name, t] : m.tensors().tensors) EXPECT_EQ(back.tensors().tensors.at(name).data, t.data) << name;
  }
}

TEST(ModelFile, AWiderModelMapsTheQuantitiesToItsWidth) {
  ModelSpec spec;
  spec.polarity = true;
  spec.embedding = 32;
  const auto shapes = expected_tensors(spec);
  EXPECT_EQ(shapes.at("eventconv.linear.weight"), (std::vector<std::int64_t>{32, 8}));
  EXPECT_EQ(shapes.at("transformer.encoder.layers.0.linear1.weight"), (std::vector<std::int64_t>{64, 32}));
  EXPECT_EQ(shapes.at("classifier.weight"), (std::vector<std::int64_t>{2, 32}));
  TensorFile f = GnnTransformer::random(spec, 2).tensors();
  f.metadata.erase("width");  // the same tensors read as a paper-width model no longer fit
  EXPECT_NE(error_of(f).find("'classifier.weight' has shape [2x32], expected [2x8]"), std::string::npos) << error_of(f);
}

TEST(ModelFile, MissingTensor) {
  TensorFile f = good_file();
  f.tensors.erase("transformer.decoder.layers.1.norm3.bias");
  EXPECT_NE(error_of(f).find("tensor 'transformer.decoder.layers.1.norm3.bias' is missing"), std::string::npos) << error_of(f);
}

TEST(ModelFile, MisnamedTensor) {
  TensorFile f = good_file();
  auto node = f.tensors.extract("classifier.weight");
  node.key() = "classifer.weight";
  f.tensors.insert(std::move(node));
  const std::string e = error_of(f);
  EXPECT_NE(e.find("'classifier.weight' is missing"), std::string::npos) << e;
}

TEST(ModelFile, UnexpectedTensor) {
  TensorFile f = good_file();
  f.tensors["transformer.encoder.layers.2.norm1.weight"] = f.tensors.at("transformer.encoder.norm.weight");
  EXPECT_NE(error_of(f).find("unexpected tensor 'transformer.encoder.layers.2.norm1.weight'"), std::string::npos);
}

TEST(ModelFile, WrongShape) {
  TensorFile f = good_file();
  f.tensors.at("target.weight").shape = {49};
  EXPECT_NE(error_of(f).find("'target.weight' has shape [49], expected [7x7]"), std::string::npos) << error_of(f);
}

TEST(ModelFile, NotFinite) {
  TensorFile f = good_file();
  f.tensors.at("eventconv.linear.bias").data[3] = std::nanf("");
  EXPECT_NE(error_of(f).find("'eventconv.linear.bias' element 3 is not finite"), std::string::npos);
}

TEST(ModelFile, BadMetadata) {
  for (const auto& [key, value, expect] : std::vector<std::tuple<std::string, std::string, std::string>>{
           {"quantities", "5", "must be 3, 4, 6 or 7"}, {"layers", "two", "is not an integer"},
           {"N_max", "0", "'N_max' must be"}, {"threshold", "1.5", "'threshold' must be"},
           {"width", "12", "'width' must be 16 or 32"}, {"polarity", "yes", "'polarity' = 'yes' is not 0 or 1"}}) {
    TensorFile f = good_file();
    f.metadata[key] = value;
    EXPECT_NE(error_of(f).find(expect), std::string::npos) << key << ": " << error_of(f);
  }
  TensorFile f = good_file();
  f.metadata.erase("T_us");
  EXPECT_NE(error_of(f).find("'T_us' is missing"), std::string::npos);
}

TEST(ModelFile, TruncatedAndGarbageFiles) {
  test::ScratchDir dir;
  const std::string path = dir.file("m.safetensors");
  write_safetensors(path, good_file());
  const std::string bytes = test::read_bytes(path);
  for (std::size_t cut : {std::size_t{3}, std::size_t{20}, bytes.size() / 2, bytes.size() - 1}) {
    test::write_bytes(path, bytes.substr(0, cut));
    EXPECT_THROW(GnnTransformer::load(path), ModelError) << "cut at " << cut;
  }
  test::write_bytes(path, std::string("\x10\x00\x00\x00\x00\x00\x00\x00{not json at all", 24));
  EXPECT_THROW(GnnTransformer::load(path), ModelError);
  EXPECT_THROW(GnnTransformer::load(dir.file("absent.safetensors")), ModelError);
}

}  // namespace
}  // namespace evd
