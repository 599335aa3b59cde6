// The model reproduces the golden vectors PyTorch computed (../shared/golden/README.md): for all
// 16 Cases x quantity subsets, h within 1e-5 and logits within 1e-4 on every graph; the fast
// Eigen pass equals the scalar reference of tests/model/reference_model.hpp; and an event's
// score does not depend on the batch it is computed in.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <random>

#include "model/gnn_transformer.hpp"
#include "tests/model/reference_model.hpp"
#include "tests/support.hpp"

namespace evd {
namespace {

struct GoldenGraph {
  std::vector<test::RawNode> nodes;
  std::vector<double> h, logits;
  double p_real;
};

void fill(GraphBatch& batch, std::size_t e, const std::vector<test::RawNode>& nodes, const ModelSpec& s) {
  batch.nodes[e] = static_cast<std::uint8_t>(nodes.size());
  for (std::size_t j = 0; j < nodes.size(); ++j)
    batch.set_node(e, static_cast<int>(j), nodes[j].dx, nodes[j].dy, nodes[j].age_us, s.L, s.T_us);
}

class Golden : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string path = test::shared_file("golden/graphs.json");
    if (path.empty()) GTEST_SKIP() << "shared file absent: ../shared/golden/graphs.json";
    std::ifstream in(path);
    json_ = nlohmann::json::parse(in);
    dir_ = path.substr(0, path.rfind('/') + 1);
  }
  std::vector<GoldenGraph> graphs(const nlohmann::json& c) const {
    std::vector<GoldenGraph> out;
    for (const auto& g : c["graphs"]) {
      GoldenGraph gg;
      const auto ev = g["event"];
      gg.nodes.push_back({0, 0, 0});
      for (const auto& n : g["neighbors"])
        gg.nodes.push_back({n[0].get<int>() - ev[0].get<int>(), n[1].get<int>() - ev[1].get<int>(), ev[2].get<std::int64_t>() - n[2].get<std::int64_t>()});
      gg.h = g["h"].get<std::vector<double>>();
      gg.logits = g["logits"].get<std::vector<double>>();
      gg.p_real = g["p_real"].get<double>();
      out.push_back(gg);
    }
    return out;
  }
  nlohmann::json json_;
  std::string dir_;
};

TEST_F(Golden, AllSixteenCasesReproduceHAndLogits) {
  ASSERT_EQ(json_["cases"].size(), 16u);
  for (const auto& c : json_["cases"]) {
    const std::string name = c["name"];
    const GnnTransformer model = GnnTransformer::load(dir_ + c["weights_file"].get<std::string>());
    ASSERT_EQ(model.spec().quantities, c["quantities"].get<int>()) << name;
    ASSERT_EQ(model.spec().layers, c["layers"].get<int>()) << name;
    const auto gs = graphs(c);
    GraphBatch batch;
    batch.reset(model.spec().N_max, gs.size());
    batch.size = gs.size();
    for (std::size_t e = 0; e < gs.size(); ++e) fill(batch, e, gs[e].nodes, model.spec());
    std::vector<float> p(gs.size());
    GnnTransformer::Trace trace;
    model.score(batch, p.data(), &trace);
    const auto k = static_cast<std::size_t>(model.spec().quantities);
    for (std::size_t e = 0; e < gs.size(); ++e) {
      for (std::size_t i = 0; i < k; ++i) EXPECT_NEAR(trace.h[e * k + i], gs[e].h[i], 1e-5) << name << " graph " << e << " h" << i;
      EXPECT_NEAR(trace.logits[2 * e], gs[e].logits[0], 1e-4) << name << " graph " << e;
      EXPECT_NEAR(trace.logits[2 * e + 1], gs[e].logits[1], 1e-4) << name << " graph " << e;
      EXPECT_NEAR(p[e], gs[e].p_real, 1e-5) << name << " graph " << e;
    }
  }
}

TEST_F(Golden, ScalarReferenceReproducesTheGoldenVectorsToo) {
  for (const auto& c : json_["cases"]) {
    const TensorFile f = read_safetensors(dir_ + c["weights_file"].get<std::string>());
    const test::ReferenceModel ref(f, c["quantities"], c["layers"], 2, 50'000, 10);
    for (const auto& g : graphs(c)) {
      std::vector<double> h, logits;
      EXPECT_NEAR(ref.p_real(g.nodes, &h, &logits), g.p_real, 1e-6) << c["name"];
      for (std::size_t i = 0; i < h.size(); ++i) EXPECT_NEAR(h[i], g.h[i], 1e-6);
    }
  }
}

std::vector<test::RawNode> random_graph(std::mt19937_64& rng, int n_max) {
  std::uniform_int_distribution<int> count(1, n_max), d(-2, 2);
  std::uniform_int_distribution<std::int64_t> age(0, 50'000);
  std::vector<test::RawNode> nodes{{0, 0, 0}};
  const int n = count(rng);
  std::vector<std::int64_t> ages;
  for (int j = 1; j < n; ++j) ages.push_back(age(rng));
  std::sort(ages.begin(), ages.end());  // latest first
  for (auto a : ages) nodes.push_back({d(rng), d(rng), a});
  return nodes;
}

TEST(Model, FastPassEqualsScalarReferenceOnRandomGraphs) {
  std::mt19937_64 rng(11);
  for (int width : {0, 16, 32})
  for (int q : {3, 4, 6, 7})
    for (int layers = 0; layers <= 3; ++layers) {
      ModelSpec spec;
      spec.quantities = q;
      spec.layers = layers;
      spec.embedding = width;
      const GnnTransformer model = GnnTransformer::random(spec, 100 + static_cast<std::uint64_t>(width * 100 + q * 10 + layers));
      const test::ReferenceModel ref(model.tensors(), q, layers, spec.L, spec.T_us, spec.N_max);
      GraphBatch batch;
      batch.reset(spec.N_max, 300);
      batch.size = 300;
      std::vector<std::vector<test::RawNode>> gs;
      for (std::size_t e = 0; e < 300; ++e) {
        gs.push_back(random_graph(rng, spec.N_max));
        fill(batch, e, gs.back(), spec);
      }
      std::vector<float> p(300);
      model.score(batch, p.data());
      for (std::size_t e = 0; e < 300; ++e) ASSERT_NEAR(p[e], ref.p_real(gs[e]), 1e-5) << spec.name() << ", graph " << e;
    }
}

TEST(Model, ScoreDoesNotDependOnBatchMatesOrPosition) {
  std::mt19937_64 rng(5);
  ModelSpec spec;
  const GnnTransformer model = GnnTransformer::random(spec, 3);
  std::vector<std::vector<test::RawNode>> gs;
  for (int i = 0; i < 257; ++i) gs.push_back(random_graph(rng, spec.N_max));
  std::vector<float> alone(gs.size());
  for (std::size_t e = 0; e < gs.size(); ++e) {
    GraphBatch one;
    one.reset(spec.N_max, 1);
    one.size = 1;
    fill(one, 0, gs[e], spec);
    model.score(one, &alone[e]);
  }
  for (std::size_t batch_size : {2u, 3u, 17u, 64u, 257u}) {
    for (std::size_t start = 0; start < gs.size(); start += batch_size) {
      const std::size_t n = std::min(batch_size, gs.size() - start);
      GraphBatch b;
      b.reset(spec.N_max, n + 5);  // spare capacity too
      b.size = n;
      for (std::size_t e = 0; e < n; ++e) fill(b, e, gs[start + e], spec);
      std::vector<float> p(n);
      model.score(b, p.data());
      for (std::size_t e = 0; e < n; ++e) ASSERT_EQ(p[e], alone[start + e]) << "batch " << batch_size << " event " << start + e;
    }
  }
}

}  // namespace
}  // namespace evd
