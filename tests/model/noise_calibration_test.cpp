// The noise calibration (model/noise_calibration.hpp): the fit recovers the weights that made its
// data; the identity leaves every score bit for bit; a calibrated score is the formula applied to
// the network's logits and the batch's rates; the weights survive the file; bad ones are refused.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "model/gnn_transformer.hpp"
#include "tests/support.hpp"

namespace evd {
namespace {

GraphBatch random_batch(int n_max, std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> f(0.05f, 0.95f), rate(0.f, 40.f);
  std::uniform_int_distribution<int> nodes(1, n_max);
  GraphBatch b;
  b.reset(n_max, n);
  b.size = n;
  for (std::size_t e = 0; e < n; ++e) {
    b.nodes[e] = static_cast<std::uint8_t>(nodes(rng));
    b.noise_rate[e] = rate(rng);
    for (int j = 0; j < b.nodes[e]; ++j) {
      b.x(j, e) = f(rng);
      b.y(j, e) = f(rng);
      b.t(j, e) = f(rng);
      b.p(j, e) = static_cast<float>(rng() & 1);
    }
  }
  return b;
}

TEST(NoiseCalibration, TheFitRecoversTheWeightsThatMadeTheData) {
  const std::array<double, 4> truth{0.8, -0.5, -0.2, 0.3};
  NoiseCalibration generator;
  generator.w = truth;
  std::mt19937_64 rng(11);
  std::normal_distribution<double> logit(0, 3);
  std::uniform_real_distribution<double> rate(0, 30), u01(0, 1);
  std::vector<float> l, r;
  std::vector<std::uint8_t> y;
  for (int i = 0; i < 200'000; ++i) {
    l.push_back(static_cast<float>(logit(rng)));
    r.push_back(static_cast<float>(rate(rng)));
    y.push_back(u01(rng) < 1 / (1 + std::exp(-generator.logit(l.back(), r.back()))) ? 1 : 0);
  }
  const NoiseCalibration fit = fit_noise_calibration(l, r, y, NoiseRateParams{});
  for (std::size_t k = 0; k < 4; ++k) EXPECT_NEAR(fit.w[k], truth[k], 0.05) << "w" << k;
  // Zero weights leave samples out: the second half, weighted 0, is as if absent.
  const std::size_t half = l.size() / 2;
  std::vector<double> first_half(l.size(), 0.0);
  std::fill(first_half.begin(), first_half.begin() + static_cast<std::ptrdiff_t>(half), 1.0);
  const auto head = [half](const auto& v) { return std::vector(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(half)); };
  const NoiseCalibration weighted = fit_noise_calibration(l, r, y, NoiseRateParams{}, first_half);
  const NoiseCalibration alone = fit_noise_calibration(head(l), head(r), head(y), NoiseRateParams{});
  for (std::size_t k = 0; k < 4; ++k) EXPECT_NEAR(weighted.w[k], alone.w[k], 1e-3) << "w" << k;
  EXPECT_THROW(fit_noise_calibration(l, r, std::vector<std::uint8_t>(l.size(), 1), NoiseRateParams{}), std::invalid_argument);
  EXPECT_THROW(fit_noise_calibration(l, r, y, NoiseRateParams{}, std::vector<double>(3, 1.0)), std::invalid_argument);
}

TEST(NoiseCalibration, IdentityLeavesEveryScoreAndTheFormulaHoldsOtherwise) {
  ModelSpec spec;
  spec.polarity = true;
  const GnnTransformer plain = GnnTransformer::random(spec, 3);
  const GraphBatch batch = random_batch(spec.N_max, 100, 5);
  std::vector<float> p_plain(batch.size), p_identity(batch.size), p_calibrated(batch.size);
  GnnTransformer::Trace trace;
  plain.score(batch, p_plain.data(), &trace);
  plain.with_calibration(NoiseCalibration{}).score(batch, p_identity.data());
  EXPECT_EQ(p_identity, p_plain);
  NoiseCalibration c;
  c.w = {1.3, -0.4, -0.15, 0.6};
  const GnnTransformer calibrated = plain.with_calibration(c);
  EXPECT_NE(calibrated.spec().name().find("noise-calibrated"), std::string::npos);
  calibrated.score(batch, p_calibrated.data());
  for (std::size_t e = 0; e < batch.size; ++e) {
    const double l = static_cast<double>(trace.logits[2 * e + 1]) - trace.logits[2 * e];
    EXPECT_NEAR(p_calibrated[e], 1 / (1 + std::exp(-c.logit(l, batch.noise_rate[e]))), 2e-6) << "event " << e;
  }
  EXPECT_NE(p_calibrated, p_plain);
  std::vector<float> p_again(batch.size);
  calibrated.with_calibration(std::nullopt).score(batch, p_again.data());
  EXPECT_EQ(p_again, p_plain);
}

TEST(NoiseCalibration, TheFileKeepsItAndBadValuesAreRefused) {
  test::ScratchDir dir;
  NoiseCalibration c;
  c.w = {1.25, -0.1, 1.0 / 3.0, 0.7};
  c.rate = {1500, 50'000};
  GnnTransformer::random(ModelSpec{}, 2).with_calibration(c).save(dir.file("m.safetensors"));
  const auto back = GnnTransformer::load(dir.file("m.safetensors")).spec().calibration;
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(back->w, c.w);
  EXPECT_EQ(back->rate, c.rate);
  for (const auto& [key, value, expect] : std::vector<std::tuple<std::string, std::string, std::string>>{
           {"noise_calibration", "1 2 3", "not four finite numbers"}, {"noise_calibration", "1 2 3 nan", "not four finite numbers"},
           {"noise_calibration", "1 2 3 4 5", "more than four"}, {"noise_support_us", "0", "not a positive integer"},
           {"noise_window_us", "ten", "not a positive integer"}}) {
    TensorFile f = GnnTransformer::load(dir.file("m.safetensors")).tensors();
    f.metadata[key] = value;
    write_safetensors(dir.file("bad.safetensors"), f);
    try {
      GnnTransformer::load(dir.file("bad.safetensors"));
      ADD_FAILURE() << key << " = " << value << ": no error";
    } catch (const ModelError& e) {
      EXPECT_NE(std::string(e.what()).find(expect), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("bad.safetensors"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace evd
