// Metrics (baselines.md): hand-computed confusion matrices, the empty and one-class cases
// (undefined, never a division by zero), ROC/AUC of perfect, random, inverted and tied scorers
// and of a rule filter's parameter sweep, and ESR's sense on structured versus uniform streams.
#include <gtest/gtest.h>

#include <random>

#include "stages/metrics.hpp"

namespace evd {
namespace {

Confusion make(std::uint64_t tp, std::uint64_t fp, std::uint64_t tn, std::uint64_t fn) {
  Confusion c;
  c.tp = tp, c.fp = fp, c.tn = tn, c.fn = fn;
  return c;
}

TEST(Metrics, HandComputedConfusion) {
  Confusion c;
  for (int i = 0; i < 40; ++i) c.add(true, true);
  for (int i = 0; i < 10; ++i) c.add(false, true);
  for (int i = 0; i < 45; ++i) c.add(false, false);
  for (int i = 0; i < 5; ++i) c.add(true, false);
  ASSERT_EQ(c.total(), 100u);
  const Measures m = measures(c);
  EXPECT_DOUBLE_EQ(*m.accuracy, 0.85);
  EXPECT_DOUBLE_EQ(*m.sr, 0.8);
  EXPECT_DOUBLE_EQ(*m.nr, 0.1);
  EXPECT_DOUBLE_EQ(*m.paper_snr, 8.0);
  EXPECT_DOUBLE_EQ(*m.tpr, 40.0 / 45.0);
  EXPECT_DOUBLE_EQ(*m.tnr, 45.0 / 55.0);
  EXPECT_DOUBLE_EQ(*m.fpr, 10.0 / 55.0);
  EXPECT_DOUBLE_EQ(*m.f1, 80.0 / 95.0);
  EXPECT_DOUBLE_EQ(*m.out_snr, 4.0);
  EXPECT_NEAR(*m.snr_db, 6.0206, 1e-4);
  EXPECT_DOUBLE_EQ(*m.balanced_accuracy, (40.0 / 45.0 + 45.0 / 55.0) / 2);
  // Equal classes: the balanced accuracy is the accuracy.
  EXPECT_DOUBLE_EQ(*measures(make(30, 10, 40, 20)).balanced_accuracy, 0.7);
}

TEST(Metrics, EmptyAndOneClassAreUndefinedNotDividedByZero) {
  const Measures empty = measures(Confusion{});
  EXPECT_FALSE(empty.accuracy || empty.sr || empty.nr || empty.paper_snr || empty.tpr || empty.tnr || empty.fpr || empty.f1 ||
               empty.out_snr || empty.snr_db);
  const Measures all_real = measures(make(10, 0, 0, 0));
  EXPECT_DOUBLE_EQ(*all_real.accuracy, 1.0);
  EXPECT_DOUBLE_EQ(*all_real.tpr, 1.0);
  EXPECT_DOUBLE_EQ(*all_real.f1, 1.0);
  EXPECT_FALSE(all_real.tnr || all_real.fpr || all_real.nr || all_real.paper_snr || all_real.out_snr || all_real.snr_db || all_real.balanced_accuracy);
  const Measures all_noise = measures(make(0, 0, 10, 0));
  EXPECT_DOUBLE_EQ(*all_noise.tnr, 1.0);
  EXPECT_DOUBLE_EQ(*all_noise.fpr, 0.0);
  EXPECT_DOUBLE_EQ(*all_noise.nr, 0.0);
  EXPECT_FALSE(all_noise.tpr || all_noise.sr || all_noise.f1 || all_noise.paper_snr);
  const Measures nothing_kept = measures(make(0, 0, 7, 3));  // SR undefined, outSNR undefined
  EXPECT_FALSE(nothing_kept.sr || nothing_kept.out_snr);
  EXPECT_DOUBLE_EQ(*nothing_kept.paper_snr, 0.0);
}

TEST(Metrics, RocOfPerfectRandomInvertedAndTiedScorers) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(0, 1);
  std::vector<float> perfect, random, inverted, tied;
  std::vector<std::uint8_t> labels;
  for (int i = 0; i < 20000; ++i) {
    const bool real = i % 2 == 0;
    labels.push_back(real ? kReal : kNoise);
    perfect.push_back(real ? 0.5f + 0.5f * u(rng) : 0.5f * u(rng));
    inverted.push_back(1.f - perfect.back());
    random.push_back(u(rng));
    tied.push_back(0.5f);
  }
  const Roc p = roc_from_scores(perfect, labels);
  EXPECT_EQ(p.kind, RocKind::score_sweep);
  EXPECT_DOUBLE_EQ(*p.auc, 1.0);
  EXPECT_NEAR(*roc_from_scores(random, labels).auc, 0.5, 0.02);
  EXPECT_DOUBLE_EQ(*roc_from_scores(inverted, labels).auc, 0.0);
  const Roc t = roc_from_scores(tied, labels);
  ASSERT_EQ(t.points.size(), 2u);  // (0,0), then everything at once: (1,1)
  EXPECT_DOUBLE_EQ(*t.auc, 0.5);
  const std::vector<std::uint8_t> one_class(labels.size(), kReal);
  EXPECT_FALSE(roc_from_scores(random, one_class).auc);
}

TEST(Metrics, ParameterSweepIsClosedToTheCorners) {
  const std::vector<Confusion> one{make(80, 20, 80, 20)};  // FPR 0.2, TPR 0.8
  const Roc r = roc_from_settings(one);
  EXPECT_EQ(r.kind, RocKind::parameter_sweep);
  ASSERT_EQ(r.points.size(), 3u);
  EXPECT_DOUBLE_EQ(r.points.front().fpr, 0.0);
  EXPECT_DOUBLE_EQ(r.points.back().tpr, 1.0);
  EXPECT_NEAR(*r.auc, 0.2 * 0.4 + 0.8 * 0.9, 1e-12);
  const std::vector<Confusion> unordered{make(90, 50, 50, 10), make(50, 5, 95, 50)};
  const Roc two = roc_from_settings(unordered);
  EXPECT_TRUE(std::is_sorted(two.points.begin(), two.points.end(), [](const RocPoint& a, const RocPoint& b) { return a.fpr < b.fpr; }));
  EXPECT_FALSE(roc_from_settings(std::vector<Confusion>{make(0, 5, 5, 0)}).auc);  // no real events: undefined
}

TEST(Metrics, EsrRewardsStructure) {
  const Geometry g{346, 260};
  std::mt19937 rng(2);
  std::uniform_int_distribution<int> x(0, 345), y(0, 259), line(0, 299);
  std::vector<Event> uniform, structured;
  for (int i = 0; i < 60000; ++i) {
    uniform.push_back(Event{i, static_cast<std::int16_t>(x(rng)), static_cast<std::int16_t>(y(rng)), 1});
    structured.push_back(Event{i, static_cast<std::int16_t>(line(rng)), 100, 1});
  }
  const double u = *esr(uniform, g), s = *esr(structured, g);
  EXPECT_NEAR(u, 0.447, 0.02);  // sqrt(1/K * K(1 - exp(-2N/3K))) for N = 30000, K = 89960
  EXPECT_NEAR(s, 1.0, 0.02);
  EXPECT_FALSE(esr(std::span<const Event>(uniform.data(), 29999), g));
}

TEST(Metrics, WindowedConfusionCountsEachEventInItsWindow) {
  WindowedConfusion w(1000, 10);
  w.add(999, true, true);    // before the start: not counted
  w.add(1000, true, true);   // window 0, first microsecond
  w.add(1009, false, true);  // window 0, last microsecond
  w.add(1010, false, false); // window 1
  w.add(1035, true, false);  // window 3; window 2 stays empty
  ASSERT_EQ(w.windows().size(), 4u);
  EXPECT_EQ(w.windows()[0].tp, 1u);
  EXPECT_EQ(w.windows()[0].fp, 1u);
  EXPECT_EQ(w.windows()[1].tn, 1u);
  EXPECT_EQ(w.windows()[2].total(), 0u);
  EXPECT_FALSE(measures(w.windows()[2]).sr);  // an empty window's SR is undefined, not 0
  EXPECT_EQ(w.windows()[3].fn, 1u);
  EXPECT_THROW(WindowedConfusion(0, 0), std::invalid_argument);
}

}  // namespace
}  // namespace evd
