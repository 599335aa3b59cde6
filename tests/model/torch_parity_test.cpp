// The libtorch twin of the model (model/training/): it reproduces PyTorch's golden vectors; the
// Eigen forward pass equals its forward pass within 1e-5 on 10 000 real graph samples for every
// Case and quantity subset, with and without the polarity quantity, at the paper's width and the wider ones; and training learns, exports a file the pipeline loads, and gives
// the same weights for the same seed. Built only when libtorch is found.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>

#include "io/graph_dataset.hpp"
#include <evdenoise/reader.hpp>
#include "model/training/torch_model.hpp"
#include "model/training/trainer.hpp"
#include "stages/graph_sampling.hpp"
#include "stages/noise_injection.hpp"
#include "tests/support.hpp"

namespace evd {
namespace {

// Graph samples of the real DAVIS346 recording with `noise` injected, `per_class` of each class,
// measured with `support` (empty without the shared recordings).
GraphSamples demo_samples(const NoiseSpec& noise, std::size_t per_class, std::uint64_t seed, const SupportCountParams& support, const std::string& what) {
  GraphSamples s;
  const std::string demo = test::shared_data("emlb-demo-davis346/demo-01.aedat4");
  if (demo.empty()) return s;
  NoiseInjector injector({346, 260}, noise);
  EventChunk noisy;
  injector.inject(read_all(demo), noisy);
  test::ScratchDir dir;
  test::write_events(dir.file("noisy.h5"), noisy, {346, 260});
  auto reader = open_reader(dir.file("noisy.h5"));
  append_graph_samples(*reader, choose_balanced(noisy.labels, per_class, seed), Window{2, 50'000, 10}, 0, 0.8, seed, s, NoiseRateParams{}, support);
  s.scenes.push_back({what, "demo"});
  return s;
}

// 5000 real + 5000 noise graphs from the real DAVIS346 recording with 5 Hz/pixel shot noise.
const GraphSamples& real_samples() {
  static const GraphSamples samples = [] {
    NoiseSpec spec;
    spec.shot_rate_hz = 5;
    return demo_samples(spec, 5000, 3, {}, "demo-01.aedat4 + 5 Hz shot noise");
  }();
  return samples;
}

// The same recording with shot noise and hot pixels, with every stream measure (the standard
// support counts, rates, pixel activity): what stream-input models read.
const GraphSamples& measured_samples() {
  static const GraphSamples samples = [] {
    NoiseSpec spec;
    spec.shot_rate_hz = 3;
    spec.hot_pixels = 40;
    spec.hot_rate_hz = 200;
    return demo_samples(spec, 3000, 4, SupportCountParams::standard(), "demo-01.aedat4 + 3 Hz shot noise and hot pixels");
  }();
  return samples;
}

torch::Tensor torch_p_real(TorchGnnTransformer& model, const GraphTensors& g) {
  torch::NoGradGuard no_grad;
  model->eval();
  return torch::softmax(model->forward(g), 1).select(1, 1).contiguous();
}

TEST(TorchTwin, ReproducesTheGoldenVectors) {
  const std::string path = test::shared_file("golden/graphs.json");
  if (path.empty()) GTEST_SKIP() << "shared file absent: ../shared/golden/graphs.json";
  const auto json = nlohmann::json::parse(std::ifstream(path));
  const std::string dir = path.substr(0, path.rfind('/') + 1);
  ASSERT_EQ(json["cases"].size(), 16u);
  for (const auto& c : json["cases"]) {
    const TensorFile f = read_safetensors(dir + c["weights_file"].get<std::string>());
    ModelSpec spec;
    spec.quantities = c["quantities"];
    spec.layers = c["layers"];
    TorchGnnTransformer model(spec, 0.0);
    model->import_tensors(f);
    GraphSamples s;
    for (const auto& g : c["graphs"]) {
      const auto ev = g["event"];
      std::vector<float> x(10, 0.f), y(10, 0.f), t(10, 0.f);
      x[0] = offset_feature(0, 2), y[0] = offset_feature(0, 2), t[0] = age_feature(0, 50'000, age_scale(50'000));
      std::size_t j = 1;
      for (const auto& n : g["neighbors"]) {
        x[j] = offset_feature(n[0].get<int>() - ev[0].get<int>(), 2);
        y[j] = offset_feature(n[1].get<int>() - ev[1].get<int>(), 2);
        t[j] = age_feature(ev[2].get<std::int64_t>() - n[2].get<std::int64_t>(), 50'000, age_scale(50'000));
        ++j;
      }
      s.x.insert(s.x.end(), x.begin(), x.end());
      s.y.insert(s.y.end(), y.begin(), y.end());
      s.t.insert(s.t.end(), t.begin(), t.end());
      s.nodes.push_back(static_cast<std::uint8_t>(j));
      s.label.push_back(0);
      s.split.push_back(0);
    }
    const torch::Tensor p = torch_p_real(model, to_tensors(s));
    for (std::size_t e = 0; e < c["graphs"].size(); ++e)
      EXPECT_NEAR(p[static_cast<std::int64_t>(e)].item<double>(), c["graphs"][e]["p_real"].get<double>(), 1e-5) << c["name"] << " graph " << e;
  }
}

TEST(TorchTwin, EigenForwardEqualsLibtorchOnTenThousandRealGraphsForEveryCase) {
  const GraphSamples& s = real_samples();
  if (s.size() == 0) GTEST_SKIP() << "shared recording absent: ../shared/data/emlb-demo-davis346/demo-01.aedat4";
  ASSERT_EQ(s.size(), 10'000u);
  const GraphTensors g = to_tensors(s);
  for (const int width : {0, 16, 32})
  for (const bool polarity : {false, true})
  for (const int q : {3, 4, 6, 7})
    for (int layers = 0; layers <= 3; ++layers) {
      torch::manual_seed(static_cast<std::uint64_t>(1000 * width + 100 * polarity + 10 * q + layers));
      ModelSpec spec;
      spec.quantities = q;
      spec.layers = layers;
      spec.polarity = polarity;
      spec.embedding = width;
      TorchGnnTransformer twin(spec, 0.0);
      const GnnTransformer eigen = GnnTransformer::from_tensors(twin->export_tensors({}), "exported");
      const std::vector<float> p = score_graph_samples(eigen, s);
      const torch::Tensor expected = torch_p_real(twin, g);
      const float* e = expected.data_ptr<float>();
      double worst = 0;
      for (std::size_t i = 0; i < p.size(); ++i) worst = std::max(worst, std::abs(static_cast<double>(p[i]) - e[i]));
      EXPECT_LE(worst, 1e-5) << spec.name();
      if (polarity) {  // the quantity matters: flipping every neighbour's polarity changes scores
        GraphSamples flipped = s;
        for (std::size_t i = 0; i < flipped.p.size(); ++i)
          if (i % static_cast<std::size_t>(s.N_max) != 0) flipped.p[i] ^= 1;
        const std::vector<float> f = score_graph_samples(eigen, flipped);
        double moved = 0;
        for (std::size_t i = 0; i < p.size(); ++i) moved = std::max(moved, std::abs(static_cast<double>(p[i]) - f[i]));
        EXPECT_GT(moved, 1e-4) << spec.name();
      }
    }
}

// Stream inputs: the features and their two layers give the same scores in Eigen and libtorch, and
// every kind of input moves them.
TEST(TorchTwin, EigenEqualsLibtorchWithStreamInputs) {
  const GraphSamples& s = measured_samples();
  if (s.size() == 0) GTEST_SKIP() << "shared recording absent: ../shared/data/emlb-demo-davis346/demo-01.aedat4";
  ASSERT_FALSE(s.activity.empty());
  ASSERT_FALSE(s.event_rate.empty());
  const GraphTensors g = to_tensors(s);
  for (const int width : {0, 16})
    for (const int layers : {0, 2})
      for (const int hidden : {8, 16})
        for (const bool graph : {false, true}) {
          torch::manual_seed(static_cast<std::uint64_t>(1000 * graph + 100 * width + 10 * layers + hidden));
          ModelSpec spec;
          spec.layers = layers;
          spec.polarity = true;
          spec.embedding = width;
          StreamInputSpec in = StreamInputSpec::standard();
          in.hidden = hidden;
          in.graph = graph;
          spec.stream_inputs = in;
          TorchGnnTransformer twin(spec, 0.0);
          const GnnTransformer eigen = GnnTransformer::from_tensors(twin->export_tensors({}), "exported");
          ASSERT_TRUE(eigen.spec().stream_inputs);
          EXPECT_EQ(*eigen.spec().stream_inputs, in);
          const std::vector<float> p = score_graph_samples(eigen, s);
          const torch::Tensor expected = torch_p_real(twin, g);
          const float* e = expected.data_ptr<float>();
          double worst = 0;
          for (std::size_t i = 0; i < p.size(); ++i) worst = std::max(worst, std::abs(static_cast<double>(p[i]) - e[i]));
          EXPECT_LE(worst, 1e-5) << spec.name() << ", hidden " << hidden;
          const auto moved_by = [&](const std::function<void(GraphSamples&)>& change) {
            GraphSamples other = s;
            change(other);
            const std::vector<float> q = score_graph_samples(eigen, other);
            double most = 0;
            for (std::size_t i = 0; i < p.size(); ++i) most = std::max(most, std::abs(static_cast<double>(p[i]) - q[i]));
            return most;
          };
          EXPECT_GT(moved_by([](GraphSamples& o) { for (auto& v : o.noise_rate) v *= 4; }), 1e-4) << "noise rate";
          EXPECT_GT(moved_by([](GraphSamples& o) { for (auto& v : o.event_rate) v *= 4; }), 1e-4) << "event rate";
          EXPECT_GT(moved_by([](GraphSamples& o) { for (auto& v : o.support_counts) v = static_cast<std::uint8_t>(v / 2); }), 1e-4) << "counts";
          EXPECT_GT(moved_by([](GraphSamples& o) { for (std::size_t i = 0; i < o.activity.size(); i += 2) o.activity[i] += 50; }), 1e-4) << "activity";
        }
  // Samples measured otherwise, or without the measures, are refused.
  ModelSpec spec;
  spec.polarity = true;
  spec.stream_inputs = StreamInputSpec::standard();
  const GnnTransformer eigen = GnnTransformer::from_tensors(TorchGnnTransformer(spec, 0.0)->export_tensors({}), "exported");
  GraphSamples other = s;
  other.activity_bin_us = 1000;
  EXPECT_THROW(score_graph_samples(eigen, other), std::invalid_argument);
  other = s;
  other.activity.clear();
  EXPECT_THROW(score_graph_samples(eigen, other), std::invalid_argument);
  // Scaled pixel activity is part of the file; it refuses samples counted raw.
  spec.stream_inputs->measures.activity_floor_us = 8192;
  const GnnTransformer scaled = GnnTransformer::from_tensors(TorchGnnTransformer(spec, 0.0)->export_tensors({}), "exported");
  ASSERT_TRUE(scaled.spec().stream_inputs);
  EXPECT_EQ(scaled.spec().stream_inputs->measures.activity_floor_us, 8192);
  EXPECT_THROW(score_graph_samples(scaled, s), std::invalid_argument);
  other = s;
  other.activity_floor_us = 8192;
  EXPECT_NO_THROW(score_graph_samples(scaled, other));
  // Whether the graph enters the stream inputs is part of the file, and must match the tensors.
  TensorFile file = TorchGnnTransformer(spec, 0.0)->export_tensors({});
  file.metadata["stream_inputs_graph"] = "2";
  EXPECT_THROW(GnnTransformer::from_tensors(file, "exported"), ModelError);
  file.metadata["stream_inputs_graph"] = "1";  // its first layer takes the features alone
  EXPECT_THROW(GnnTransformer::from_tensors(file, "exported"), ModelError);
}

// Trained with stream inputs, the exported file scores as its libtorch twin does.
TEST(Trainer, TrainsWithStreamInputsAndExportsWhatTheTwinScores) {
  const GraphSamples& s = measured_samples();
  if (s.size() == 0) GTEST_SKIP() << "shared recording absent: ../shared/data/emlb-demo-davis346/demo-01.aedat4";
  TrainConfig c;
  c.spec.polarity = true;
  c.spec.layers = 1;
  StreamInputSpec in = StreamInputSpec::standard();
  c.spec.stream_inputs = in;
  c.spec.operating_point = OperatingPointParams{};
  c.epochs = 4;
  c.batch = 128;
  const TrainResult r = train_model(s, c, {});
  EXPECT_GT(r.epochs.back().validation_accuracy, 0.8);
  const GnnTransformer model = GnnTransformer::from_tensors(r.weights, "trained");
  ASSERT_TRUE(model.spec().stream_inputs);
  ASSERT_TRUE(model.spec().operating_point);
  TorchGnnTransformer twin(model.spec(), 0.0);
  twin->import_tensors(r.weights);
  const std::vector<float> p = score_graph_samples(model, s);
  const torch::Tensor expected = torch_p_real(twin, to_tensors(s));
  double worst = 0;
  for (std::size_t i = 0; i < p.size(); ++i) worst = std::max(worst, std::abs(static_cast<double>(p[i]) - expected.data_ptr<float>()[i]));
  EXPECT_LE(worst, 1e-5);
  GraphSamples missing = s;
  missing.event_rate.clear();
  EXPECT_THROW(train_model(missing, c, {}), std::invalid_argument);
}

TEST(Trainer, LearnsExportsALoadableModelAndRepeatsItselfForTheSameSeed) {
  const GraphSamples& s = real_samples();
  if (s.size() == 0) GTEST_SKIP() << "shared recording absent: ../shared/data/emlb-demo-davis346/demo-01.aedat4";
  TrainConfig c;
  c.spec.quantities = 4;
  c.spec.layers = 1;
  c.epochs = 3;
  c.batch = 128;
  const TrainResult a = train_model(s, c, {{"trained_on", "test"}});
  ASSERT_EQ(a.epochs.size(), 3u);
  EXPECT_LT(a.epochs.back().train_loss, a.epochs.front().train_loss);
  EXPECT_GT(a.epochs.back().validation_accuracy, 0.75);  // 5 Hz noise around real edges is easy to tell apart
  EXPECT_EQ(a.weights.metadata.at("trained_on"), "test");
  const GnnTransformer model = GnnTransformer::from_tensors(a.weights, "trained");
  EXPECT_EQ(model.spec().L, s.L);
  EXPECT_EQ(model.spec().N_max, s.N_max);
  const TrainResult b = train_model(s, c, {{"trained_on", "test"}});
  for (const auto& [name, t] : a.weights.tensors) EXPECT_EQ(t.data, b.weights.tensors.at(name).data) << name;
  GraphSamples one_class = s;
  std::fill(one_class.label.begin(), one_class.label.end(), kReal);
  EXPECT_THROW(train_model(one_class, c, {}), std::invalid_argument);
}

TEST(Trainer, TagWeightsGiveEveryTagTheSameTotal) {
  const GraphSamples s = test::two_tag_samples();
  const torch::Tensor w = tag_weights(s, 0);
  ASSERT_EQ(w.size(0), 4);
  EXPECT_FLOAT_EQ(w[0].item<float>(), 2.f / 3.f);
  EXPECT_FLOAT_EQ(w[1].item<float>(), 2.f / 3.f);
  EXPECT_FLOAT_EQ(w[2].item<float>(), 2.f);
  EXPECT_FLOAT_EQ(w[3].item<float>(), 2.f / 3.f);
  EXPECT_FLOAT_EQ(w.sum().item<float>(), 4.f);  // a mean of 1
  const torch::Tensor test = tag_weights(s, 1);
  EXPECT_FLOAT_EQ(test[0].item<float>(), 1.f);
  EXPECT_FLOAT_EQ(test[1].item<float>(), 1.f);
}

// `evdenoise train` is `evdenoise-train` run from the program's folder, with its arguments passed on.
TEST(Trainer, RunsAsEvdenoiseTrain) {
  std::string help;
  ASSERT_EQ(test::run_cli("train --help", &help), 0);
  EXPECT_NE(help.find("evdenoise-train"), std::string::npos) << help;
  EXPECT_NE(help.find("--stream-inputs"), std::string::npos) << help;
  test::ScratchDir dir;
  EXPECT_EQ(test::run_cli("-v train --data " + dir.file("missing.h5") + " --out " + dir.file("model.safetensors")), 2);  // a bad input file
  EXPECT_FALSE(std::filesystem::exists(dir.file("model.safetensors")));
}

}  // namespace
}  // namespace evd
