// The noise calibration (model/noise_calibration.hpp): the fit recovers the weights (and count
// tables) that made its data; the identity leaves every score bit for bit; a calibrated score is
// the formula applied to the network's logits and the batch's rates and counts; the weights
// survive the file; bad ones are refused.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "model/gnn_transformer.hpp"
#include "tests/support.hpp"

namespace evd {
namespace {

using test::random_graph_batch;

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
  const NoiseCalibration fit = fit_noise_calibration({l, r, y, {}, {}}, NoiseRateParams{});
  for (std::size_t k = 0; k < 4; ++k) EXPECT_NEAR(fit.w[k], truth[k], 0.05) << "w" << k;
  EXPECT_TRUE(fit.table.empty());
  // Zero weights leave samples out: the second half, weighted 0, is as if absent.
  const std::size_t half = l.size() / 2;
  std::vector<double> first_half(l.size(), 0.0);
  std::fill(first_half.begin(), first_half.begin() + static_cast<std::ptrdiff_t>(half), 1.0);
  const auto head = [half](const auto& v) { return std::vector(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(half)); };
  const NoiseCalibration weighted = fit_noise_calibration({l, r, y, {}, first_half}, NoiseRateParams{});
  const auto l_head = head(l), r_head = head(r);
  const auto y_head = head(y);
  const NoiseCalibration alone = fit_noise_calibration({l_head, r_head, y_head, {}, {}}, NoiseRateParams{});
  for (std::size_t k = 0; k < 4; ++k) EXPECT_NEAR(weighted.w[k], alone.w[k], 1e-3) << "w" << k;
  const std::vector<std::uint8_t> all_real(l.size(), 1);
  const std::vector<double> three(3, 1.0);
  EXPECT_THROW(fit_noise_calibration({l, r, all_real, {}, {}}, NoiseRateParams{}), std::invalid_argument);
  EXPECT_THROW(fit_noise_calibration({l, r, y, {}, three}, NoiseRateParams{}), std::invalid_argument);
}

// Two windows over a 3x3 square (counts 0..8): a table that rises with the count, steeper at a
// high rate, is what the fit gives back.
NoiseCalibration count_generator() {
  NoiseCalibration g;
  g.w = {0.8, -0.5, -0.2, 0.3};
  g.support = {1, {2000, 20000}};
  const int m = g.support.max_count();
  g.table.assign(2 * 2 * static_cast<std::size_t>(m + 1), 0.0);
  for (std::size_t d = 0; d < 2; ++d)
    for (int c = 1; c <= m; ++c) {
      const std::size_t at = 2 * (d * static_cast<std::size_t>(m + 1) + static_cast<std::size_t>(c));
      g.table[at] = (d == 0 ? 0.4 : 0.15) * c - 0.5;
      g.table[at + 1] = (d == 0 ? 0.05 : -0.03) * c;
    }
  return g;
}

TEST(NoiseCalibration, TheFitRecoversTheCountTablesThatMadeTheData) {
  const NoiseCalibration generator = count_generator();
  std::mt19937_64 rng(12);
  std::normal_distribution<double> logit(0, 2);
  std::uniform_real_distribution<double> rate(0, 30), u01(0, 1);
  std::uniform_int_distribution<int> count(0, generator.support.max_count());
  std::vector<float> l, r;
  std::vector<std::uint8_t> y, counts;
  for (int i = 0; i < 300'000; ++i) {
    l.push_back(static_cast<float>(logit(rng)));
    r.push_back(static_cast<float>(rate(rng)));
    const std::array<std::uint8_t, 2> c{static_cast<std::uint8_t>(count(rng)), static_cast<std::uint8_t>(count(rng))};
    counts.insert(counts.end(), c.begin(), c.end());
    y.push_back(u01(rng) < 1 / (1 + std::exp(-generator.logit(l.back(), r.back(), c))) ? 1 : 0);
  }
  const NoiseCalibration fit = fit_noise_calibration({l, r, y, counts, {}}, NoiseRateParams{}, generator.support);
  ASSERT_EQ(fit.table.size(), generator.table.size());
  EXPECT_EQ(fit.support, generator.support);
  // z is what the data pins down (a constant can move between w3 and the tables): compare it on
  // a grid of inputs.
  for (const double li : {-2.0, 0.0, 2.0})
    for (const double ri : {0.5, 5.0, 25.0})
      for (std::uint8_t c0 = 0; c0 <= 8; c0 += 2)
        for (std::uint8_t c1 = 0; c1 <= 8; c1 += 4) {
          const std::array<std::uint8_t, 2> c{c0, c1};
          EXPECT_NEAR(fit.logit(li, ri, c), generator.logit(li, ri, c), 0.15) << li << " " << ri << " " << int{c0} << " " << int{c1};
        }
  const std::vector<std::uint8_t> too_high(counts.size(), 9), too_few(3, 0);
  EXPECT_THROW(fit_noise_calibration({l, r, y, too_high, {}}, NoiseRateParams{}, generator.support), std::invalid_argument);
  EXPECT_THROW(fit_noise_calibration({l, r, y, too_few, {}}, NoiseRateParams{}, generator.support), std::invalid_argument);
}

TEST(NoiseCalibration, IdentityLeavesEveryScoreAndTheFormulaHoldsOtherwise) {
  ModelSpec spec;
  spec.polarity = true;
  const GnnTransformer plain = GnnTransformer::random(spec, 3);
  const GraphBatch batch = random_graph_batch(spec.N_max, 100, 5);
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

TEST(NoiseCalibration, ScoresAddTheCountTermsOfTheBatch) {
  ModelSpec spec;
  spec.polarity = true;
  const GnnTransformer plain = GnnTransformer::random(spec, 3);
  const NoiseCalibration c = count_generator();
  const GnnTransformer calibrated = plain.with_calibration(c);
  const GraphBatch batch = random_graph_batch(spec.N_max, 100, 6, 2, c.support.max_count());
  std::vector<float> p(batch.size);
  GnnTransformer::Trace trace;
  calibrated.score(batch, p.data(), &trace);
  for (std::size_t e = 0; e < batch.size; ++e) {
    const double l = static_cast<double>(trace.logits[2 * e + 1]) - trace.logits[2 * e];
    const std::array<std::uint8_t, 2> counts{batch.support_counts[e], batch.support_counts[batch.capacity + e]};
    EXPECT_NEAR(p[e], 1 / (1 + std::exp(-c.logit(l, batch.noise_rate[e], counts))), 2e-6) << "event " << e;
  }
  // A batch without counts, or with another number of windows, is refused rather than misread.
  const GraphBatch without = random_graph_batch(spec.N_max, 10, 6);
  EXPECT_THROW(calibrated.score(without, p.data()), std::invalid_argument);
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
  EXPECT_TRUE(back->support.windows_us.empty());
  NoiseCalibration counted = count_generator();
  counted.table[3] = 1.0 / 3.0;
  GnnTransformer::random(ModelSpec{}, 2).with_calibration(counted).save(dir.file("counted.safetensors"));
  const auto counted_back = GnnTransformer::load(dir.file("counted.safetensors")).spec().calibration;
  ASSERT_TRUE(counted_back.has_value());
  EXPECT_EQ(counted_back->support, counted.support);
  ASSERT_EQ(counted_back->table.size(), counted.table.size());
  for (std::size_t i = 0; i < counted.table.size(); ++i) EXPECT_FLOAT_EQ(static_cast<float>(counted_back->table[i]), static_cast<float>(counted.table[i]));
  for (const auto& [file, key, value, expect] : std::vector<std::tuple<std::string, std::string, std::string, std::string>>{
           {"m", "noise_calibration", "1 2 3", "not four finite numbers"}, {"m", "noise_calibration", "1 2 3 nan", "not four finite numbers"},
           {"m", "noise_calibration", "1 2 3 4 5", "more than four"}, {"m", "noise_support_us", "0", "not a positive integer"},
           {"m", "noise_window_us", "ten", "not a positive integer"}, {"m", "support_table", "1 2", "without 'support_windows_us'"},
           {"counted", "support_table", "1 2 3", "has 3 numbers where 2 windows of counts 0..8 need 36"},
           {"counted", "support_windows_us", "2000 1000", "positive and ascending"},
           {"counted", "support_windows_us", "2000 x", "not a number"}, {"counted", "support_radius", "0", "not a positive integer"}}) {
    TensorFile f = GnnTransformer::load(dir.file(file + ".safetensors")).tensors();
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

TEST(NoiseCalibration, ByTheRateAloneOnAModelWithStreamInputsKeepsTheirCounts) {
  ModelSpec spec;
  spec.stream_inputs = StreamInputSpec::standard();
  const std::size_t windows = spec.stream_inputs->measures.support.windows();
  ASSERT_GT(windows, 0u);
  spec.calibration = NoiseCalibration{};
  spec.calibration->rate = spec.stream_inputs->measures.rate;
  EXPECT_EQ(spec.measures().support.windows(), windows);
  EXPECT_TRUE(spec.measures().noise_rate);
  spec.stream_inputs.reset();
  EXPECT_EQ(spec.measures().support.windows(), 0u);
}

}  // namespace
}  // namespace evd
