// Noise injection (baselines.md, DND21-style): rates as asked over 10 s of a 346x260 sensor,
// ON/OFF halves, hot pixels at their rate, leak periods, every recorded event kept with label
// 1, time order, and the same output for the same seed however the input is chunked.
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include <algorithm>
#include <cmath>
#include <map>

#include <evdenoise/reader.hpp>
#include "stages/noise_injection.hpp"
#include "tests/support.hpp"

namespace evd {
namespace {

const Geometry kDavis{346, 260};

// A sparse "recording" spanning `seconds`: a few events per 100 ms at fixed places.
EventChunk recording(double seconds) {
  EventChunk c;
  for (std::int64_t t = 1'000'000; t <= 1'000'000 + static_cast<std::int64_t>(seconds * 1e6); t += 100'000)
    for (int k = 0; k < 3; ++k) c.events.push_back(Event{t, static_cast<std::int16_t>(10 + k), 20, 1});
  return c;
}

EventChunk inject_in_pieces(const EventChunk& in, const NoiseSpec& spec, std::size_t piece, NoiseCounts* counts = nullptr) {
  NoiseInjector injector(kDavis, spec);
  EventChunk all, part, merged;
  for (std::size_t i = 0; i < in.size(); i += piece) {
    part.events.assign(in.events.begin() + static_cast<long>(i), in.events.begin() + static_cast<long>(std::min(in.size(), i + piece)));
    injector.inject(part, merged);
    all.append(merged);
  }
  if (counts) *counts = injector.counts();
  return all;
}

TEST(NoiseInjection, ShotRateOnOffAndOrderOverTenSeconds) {
  NoiseSpec spec;
  spec.shot_rate_hz = 2.0;
  const EventChunk in = recording(10.0);
  NoiseCounts counts;
  const EventChunk out = inject_in_pieces(in, spec, 1000, &counts);
  const double seconds = 10.0, pixels = 346.0 * 260.0;
  const double shot = static_cast<double>(counts.shot_on + counts.shot_off);
  EXPECT_NEAR(shot / (seconds * pixels), spec.shot_rate_hz, 0.05 * spec.shot_rate_hz);
  EXPECT_LT(std::abs(static_cast<double>(counts.shot_on) - static_cast<double>(counts.shot_off)) / shot, 0.02);
  ASSERT_EQ(out.size(), in.size() + counts.injected());
  EXPECT_TRUE(std::is_sorted(out.events.begin(), out.events.end(), [](const Event& a, const Event& b) { return a.t < b.t; }));
  // Every recorded event is there, in order, labelled real; everything else is noise.
  std::size_t next = 0, noise = 0;
  for (std::size_t i = 0; i < out.size(); ++i) {
    if (next < in.size() && out.labels[i] == kReal) {
      ASSERT_EQ(out.events[i], in.events[next]) << "output event " << i;
      ++next;
    } else {
      ASSERT_EQ(out.labels[i], kNoise);
      ++noise;
    }
  }
  EXPECT_EQ(next, in.size());
  EXPECT_EQ(noise, counts.injected());
  EXPECT_GE(out.events.front().t, in.events.front().t);
  EXPECT_LE(out.events.back().t, in.events.back().t);
}

TEST(NoiseInjection, PerPixelRatesSpreadLogNormallyAroundTheMean) {
  NoiseSpec spec;
  spec.rate_spread_decades = 0.5;
  NoiseInjector injector(kDavis, spec);
  double sum = 0, sum_log = 0, sum_log2 = 0;
  const std::size_t n = 346 * 260;
  for (std::uint32_t p = 0; p < n; ++p) {
    const double r = injector.shot_rate_hz(p);
    sum += r;
    sum_log += std::log10(r);
    sum_log2 += std::log10(r) * std::log10(r);
  }
  EXPECT_NEAR(sum / static_cast<double>(n), spec.shot_rate_hz, 1e-9 * spec.shot_rate_hz);
  const double mean_log = sum_log / static_cast<double>(n);
  EXPECT_NEAR(std::sqrt(sum_log2 / static_cast<double>(n) - mean_log * mean_log), 0.5, 0.01);
}

TEST(NoiseInjection, HotPixelsFireAtTheirRateAndLeaksKeepTheirPeriod) {
  NoiseSpec spec;
  spec.shot_rate_hz = 0;
  spec.hot_pixels = 4;
  spec.hot_rate_hz = 200;
  spec.leak_rate_hz = 0.25;
  NoiseInjector probe(kDavis, spec);
  const auto hot = probe.hot_pixels();
  ASSERT_EQ(hot.size(), 4u);
  NoiseCounts counts;
  const EventChunk out = inject_in_pieces(recording(20.0), spec, 50, &counts);
  std::map<std::uint32_t, int> per_pixel;
  std::size_t leak = 0, leak_on = 0;  // away from the hot pixels, all noise is leak noise
  for (std::size_t i = 0; i < out.size(); ++i)
    if (out.labels[i] == kNoise) {
      const auto pixel = static_cast<std::uint32_t>(out.events[i].y) * 346u + static_cast<std::uint32_t>(out.events[i].x);
      ++per_pixel[pixel];
      if (std::find(hot.begin(), hot.end(), pixel) != hot.end()) continue;
      ++leak;
      leak_on += out.events[i].p;
    }
  for (const std::uint32_t p : hot) EXPECT_NEAR(per_pixel[p], 200 * 20, 0.1 * 200 * 20) << "hot pixel " << p;  // ~6 sd
  EXPECT_EQ(leak_on, leak);  // leak events are ON
  EXPECT_NEAR(static_cast<double>(leak) / (20.0 * (346 * 260 - 4)), 0.25, 0.05 * 0.25);
  EXPECT_NEAR(static_cast<double>(counts.hot), 4 * 200 * 20, 0.05 * 4 * 200 * 20);
  // A pixel's leak events come a period apart on average (4 s, jittered by 20 %).
  std::map<std::uint32_t, std::vector<std::int64_t>> times;
  for (std::size_t i = 0; i < out.size(); ++i) {
    const auto pixel = static_cast<std::uint32_t>(out.events[i].y) * 346u + static_cast<std::uint32_t>(out.events[i].x);
    if (out.labels[i] == kNoise && pixel % 97 == 0 && std::find(hot.begin(), hot.end(), pixel) == hot.end()) times[pixel].push_back(out.events[i].t);
  }
  double gaps = 0, gap_sum = 0;
  for (const auto& [pixel, ts] : times)
    for (std::size_t k = 1; k < ts.size(); ++k) {
      gap_sum += static_cast<double>(ts[k] - ts[k - 1]);
      ++gaps;
    }
  ASSERT_GT(gaps, 1000);
  EXPECT_NEAR(gap_sum / gaps, 4e6, 0.03 * 4e6);
}

TEST(NoiseInjection, SameSeedSameOutputWhateverTheChunking) {
  NoiseSpec spec;
  spec.shot_rate_hz = 3;
  spec.leak_rate_hz = 0.2;
  spec.hot_pixels = 2;
  spec.seed = 9;
  const EventChunk in = recording(1.0);
  const EventChunk a = inject_in_pieces(in, spec, 1), b = inject_in_pieces(in, spec, 7), c = inject_in_pieces(in, spec, in.size());
  EXPECT_EQ(a.events, b.events);
  EXPECT_EQ(a.labels, b.labels);
  EXPECT_EQ(a.events, c.events);
  spec.seed = 10;
  EXPECT_NE(inject_in_pieces(in, spec, 7).events, a.events);
}

TEST(NoiseInjection, RefusesBadRatesAndKeepsExistingLabels) {
  NoiseSpec bad;
  bad.shot_rate_hz = -1;
  EXPECT_THROW(NoiseInjector(kDavis, bad), std::invalid_argument);
  bad = {};
  bad.leak_rate_hz = std::nan("");
  EXPECT_THROW(NoiseInjector(kDavis, bad), std::invalid_argument);
  bad = {};
  bad.hot_pixels = 346 * 260 + 1;
  EXPECT_THROW(NoiseInjector(kDavis, bad), std::invalid_argument);
  EventChunk labelled = recording(0.5);
  labelled.labels.assign(labelled.size(), kReal);
  labelled.labels[3] = kNoise;  // already noise: stays noise
  NoiseInjector injector(kDavis, NoiseSpec{});
  EventChunk out;
  injector.inject(labelled, out);
  const auto it = std::find(out.events.begin(), out.events.end(), labelled.events[3]);
  ASSERT_NE(it, out.events.end());
  EXPECT_EQ(out.labels[static_cast<std::size_t>(it - out.events.begin())], kNoise);
}

TEST(NoiseInjection, HotPixelRatesSpreadLogUniformlyAndKeepAPolarityOfTheirOwn) {
  NoiseSpec spec;
  spec.shot_rate_hz = 0;
  spec.hot_pixels = 12;
  spec.hot_rate_hz = 20;
  spec.hot_rate_max_hz = 1000;
  spec.hot_fixed_polarity = true;
  NoiseInjector probe(kDavis, spec);
  ASSERT_EQ(probe.hot_pixels().size(), 12u);
  double lowest = 1e9, highest = 0;
  int on = 0;
  for (std::size_t i = 0; i < 12; ++i) {
    lowest = std::min(lowest, probe.hot_rate_hz(i)), highest = std::max(highest, probe.hot_rate_hz(i));
    ASSERT_GE(probe.hot_polarity(i), 0);
    on += probe.hot_polarity(i);
  }
  EXPECT_GE(lowest, 20.0);
  EXPECT_LE(highest, 1000.0);
  EXPECT_GT(highest / lowest, 5.0);  // spread, not one rate
  EXPECT_GT(on, 0);
  EXPECT_LT(on, 12);
  const EventChunk out = inject_in_pieces(recording(10.0), spec, 50);
  std::map<std::uint32_t, std::size_t> index_of;
  for (std::size_t i = 0; i < 12; ++i) index_of[probe.hot_pixels()[i]] = i;
  std::vector<int> fired(12, 0);
  for (std::size_t i = 0; i < out.size(); ++i) {
    if (out.labels[i] != kNoise) continue;
    const auto pixel = static_cast<std::uint32_t>(out.events[i].y) * 346u + static_cast<std::uint32_t>(out.events[i].x);
    ASSERT_TRUE(index_of.count(pixel)) << "noise away from the hot pixels at event " << i;
    const std::size_t h = index_of[pixel];
    ASSERT_EQ(out.events[i].p, probe.hot_polarity(h)) << "hot pixel " << h << " changed polarity";
    ++fired[h];
  }
  for (std::size_t h = 0; h < 12; ++h) {
    const double expected = probe.hot_rate_hz(h) * 10.0;
    EXPECT_NEAR(fired[h], expected, 6 * std::sqrt(expected) + 1) << "hot pixel " << h;
  }
  NoiseSpec bad = spec;
  bad.hot_rate_max_hz = 10;  // below the lowest rate
  EXPECT_THROW(NoiseInjector(kDavis, bad), std::invalid_argument);
}

// A 10x10 noise-only "recording" of 0.5 s: each event at a known place and time.
RecordedNoise small_noise_recording() {
  RecordedNoise r;
  r.geometry = {10, 10};
  for (int k = 0; k < 500; ++k) r.events.push_back(Event{5'000'000 + k * 1000, static_cast<std::int16_t>(k % 10), static_cast<std::int16_t>((k / 10) % 10), static_cast<std::uint8_t>(k & 1)});
  return r;
}

TEST(NoiseInjection, RecordedNoiseIsTiledCroppedAndLoopedAsLabelledNoise) {
  NoiseSpec spec;
  spec.shot_rate_hz = 0;
  const Geometry sensor{25, 15};  // tiles at x 0, 10, 20 (cropped to 5 columns) and y 0, 10 (cropped to 5 rows)
  EventChunk in;
  for (std::int64_t t = 1'000'000; t <= 3'000'000; t += 250'000) in.events.push_back(Event{t, 1, 1, 1});  // 2 s
  NoiseInjector injector(sensor, spec, small_noise_recording());
  EventChunk out, piece, merged;
  for (std::size_t i = 0; i < in.size(); i += 2) {
    piece.events.assign(in.events.begin() + static_cast<long>(i), in.events.begin() + static_cast<long>(std::min(in.size(), i + 2)));
    injector.inject(piece, merged);
    out.append(merged);
  }
  ASSERT_TRUE(std::is_sorted(out.events.begin(), out.events.end(), [](const Event& a, const Event& b) { return a.t < b.t; }));
  std::size_t noise = 0;
  std::vector<int> per_pixel(25 * 15, 0);
  for (std::size_t i = 0; i < out.size(); ++i) {
    if (out.labels[i] != kNoise) continue;
    ++noise;
    ASSERT_TRUE(sensor.contains(out.events[i].x, out.events[i].y));
    ++per_pixel[static_cast<std::size_t>(out.events[i].y * 25 + out.events[i].x)];
  }
  EXPECT_EQ(noise, injector.counts().transplanted);
  // 2 s of a 0.5 s loop: every pixel of the sensor fires about 4 times per 0.5 s loop (each
  // recorded pixel fires 5 times a loop), cropped tiles included.
  for (int y = 0; y < 15; ++y)
    for (int x = 0; x < 25; ++x) EXPECT_NEAR(per_pixel[static_cast<std::size_t>(y * 25 + x)], 20, 6) << "pixel " << x << "," << y;
  // The same output whatever the chunking, thinned by `keep`.
  NoiseInjector whole(sensor, spec, small_noise_recording());
  EventChunk once;
  whole.inject(in, once);
  EXPECT_EQ(once.events, out.events);
  RecordedNoise thin = small_noise_recording();
  thin.keep = 0.25;
  NoiseInjector thinned(sensor, spec, thin);
  thinned.inject(in, once);
  EXPECT_NEAR(static_cast<double>(thinned.counts().transplanted), 0.25 * static_cast<double>(noise), 0.05 * static_cast<double>(noise));
  // Refusals: no events, events outside their geometry or out of order, a bad fraction.
  RecordedNoise bad = small_noise_recording();
  bad.events[7].x = 10;
  EXPECT_THROW(NoiseInjector(sensor, spec, bad), std::invalid_argument);
  bad = small_noise_recording();
  std::swap(bad.events[3], bad.events[4]);
  EXPECT_THROW(NoiseInjector(sensor, spec, bad), std::invalid_argument);
  bad = small_noise_recording();
  bad.keep = 0;
  EXPECT_THROW(NoiseInjector(sensor, spec, bad), std::invalid_argument);
  bad.events.clear();
  bad.keep = 1;
  EXPECT_THROW(NoiseInjector(sensor, spec, bad), std::invalid_argument);
}

TEST(NoiseInjection, InputLabelsCanBeIgnored) {
  EventChunk labelled = recording(0.5);
  labelled.labels.assign(labelled.size(), kNoise);  // e.g. "background" in a segmentation label
  NoiseSpec spec;
  spec.shot_rate_hz = 0;
  spec.ignore_input_labels = true;
  NoiseInjector injector(kDavis, spec);
  EventChunk out;
  injector.inject(labelled, out);
  ASSERT_EQ(out.size(), labelled.size());
  EXPECT_EQ(std::count(out.labels.begin(), out.labels.end(), kReal), static_cast<long>(out.size()));
}

// `evdenoise inject` on the real DAVIS346 recording: the same seed gives the same bytes, every
// recorded event is still there with label 1, and an output format without labels is refused.
TEST(NoiseInjection, CommandOnARealRecordingIsReproducible) {
  EVD_REQUIRE_SHARED(demo, "emlb-demo-davis346/demo-01.aedat4");
  test::ScratchDir dir;
  const std::string args = " --shot-rate 5 --leak-rate 0.2 --hot-pixels 3 --seed 4";
  ASSERT_EQ(test::run_cli("inject " + demo + " " + dir.file("a.h5") + args), 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));  // in another second: no wall-clock stamp may differ
  ASSERT_EQ(test::run_cli("inject " + demo + " " + dir.file("b.h5") + args), 0);
  EXPECT_EQ(test::read_bytes(dir.file("a.h5")), test::read_bytes(dir.file("b.h5")));
  const EventChunk original = read_all(demo), injected = read_all(dir.file("a.h5"));
  ASSERT_TRUE(injected.has_labels());
  EventChunk real;
  for (std::size_t i = 0; i < injected.size(); ++i)
    if (injected.labels[i] == kReal) real.events.push_back(injected.events[i]);
  EXPECT_EQ(real.events, original.events);
  EXPECT_GT(injected.size(), original.size());
  EXPECT_NE(test::run_cli("inject " + demo + " " + dir.file("c.aedat4")), 0);  // AEDAT 4.0 holds no labels
  EXPECT_NE(test::run_cli("inject " + demo + " " + dir.file("d.h5") + " --shot-rate -1"), 0);
}

// `--time-stretch 3`: every recorded event is still there, in order, at its time from the first
// multiplied by 3, and the noise is injected over the stretched span at the rate asked.
TEST(NoiseInjection, CommandStretchesTheRecordingsTimeBeforeTheNoiseGoesIn) {
  test::ScratchDir dir;
  const EventChunk original = recording(2.0);
  test::write_events(dir.file("in.h5"), original, kDavis);
  std::string out;
  ASSERT_EQ(test::run_cli("inject " + dir.file("in.h5") + " " + dir.file("out.h5") + " --shot-rate 1 --time-stretch 3 --seed 2", &out), 0);
  EXPECT_NE(out.find("over 6.000 s"), std::string::npos) << out;
  const EventChunk injected = read_all(dir.file("out.h5"));
  std::vector<Event> real;
  for (std::size_t i = 0; i < injected.size(); ++i)
    if (injected.labels[i] == kReal) real.push_back(injected.events[i]);
  ASSERT_EQ(real.size(), original.size());
  for (std::size_t i = 0; i < real.size(); ++i) {
    Event expected = original.events[i];
    expected.t = original.events.front().t + 3 * (expected.t - original.events.front().t);
    ASSERT_EQ(real[i], expected) << "event " << i;
  }
  const double shot = static_cast<double>(injected.size() - real.size()) / (6.0 * kDavis.width * kDavis.height);
  EXPECT_NEAR(shot, 1.0, 0.05);
  EXPECT_NE(test::run_cli("inject " + dir.file("in.h5") + " " + dir.file("bad.h5") + " --time-stretch 0"), 0);
}

}  // namespace
}  // namespace evd
