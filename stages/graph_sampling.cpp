#include "stages/graph_sampling.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include "stages/graph_builder.hpp"
#include "stages/stream_measures.hpp"

namespace evd {

std::vector<std::uint64_t> choose_balanced(const std::vector<std::uint8_t>& labels, std::size_t per_class, std::uint64_t seed,
                                           std::uint64_t first) {
  std::vector<std::uint64_t> real, noise;
  for (std::uint64_t i = first; i < labels.size(); ++i) (labels[i] == kReal ? real : noise).push_back(i);
  const std::size_t k = std::min({per_class, real.size(), noise.size()});
  std::mt19937_64 rng(seed);
  std::vector<std::uint64_t> chosen;
  std::sample(real.begin(), real.end(), std::back_inserter(chosen), k, rng);
  std::sample(noise.begin(), noise.end(), std::back_inserter(chosen), k, rng);
  std::sort(chosen.begin(), chosen.end());
  return chosen;
}

std::vector<std::uint64_t> choose_balanced(const std::vector<std::uint8_t>& labels, std::size_t per_class, std::uint64_t seed,
                                           const std::vector<std::uint8_t>& marked, double share) {
  if (share <= 0) return choose_balanced(labels, per_class, seed);
  if (marked.size() != labels.size()) throw std::invalid_argument("choose_balanced: one mark per event");
  std::vector<std::uint64_t> real, noise, marked_noise;
  for (std::uint64_t i = 0; i < labels.size(); ++i) (labels[i] == kReal ? real : marked[i] ? marked_noise : noise).push_back(i);
  const std::size_t k = std::min({per_class, real.size(), noise.size() + marked_noise.size()});
  const std::size_t from_marked = std::min(marked_noise.size(), static_cast<std::size_t>(std::llround(std::min(1.0, share) * static_cast<double>(k))));
  const std::size_t from_rest = std::min(noise.size(), k - from_marked);
  std::mt19937_64 rng(seed);
  std::vector<std::uint64_t> chosen;
  std::sample(real.begin(), real.end(), std::back_inserter(chosen), from_marked + from_rest, rng);
  std::sample(marked_noise.begin(), marked_noise.end(), std::back_inserter(chosen), from_marked, rng);
  std::sample(noise.begin(), noise.end(), std::back_inserter(chosen), from_rest, rng);
  std::sort(chosen.begin(), chosen.end());
  return chosen;
}

void append_graph_samples(EventReader& reader, const std::vector<std::uint64_t>& chosen, const Window& window, std::uint16_t scene,
                          double train_fraction, std::uint64_t seed, GraphSamples& out, const NoiseRateParams& rate,
                          const SupportCountParams& support, std::int64_t activity_bin_us, std::int64_t activity_floor_us) {
  if (out.N_max != window.N_max || out.L != window.L || out.T_us != window.T_us)
    throw std::invalid_argument("graph samples: the window differs from the file's");
  if (out.size() == 0) {
    out.noise_support_us = rate.support_us;
    out.noise_window_us = rate.window_us;
    out.support_radius = support.radius;
    out.support_windows_us = support.windows_us;
    out.activity_bin_us = activity_bin_us;
    out.activity_floor_us = activity_floor_us;
  }
  if (out.activity_bin_us != activity_bin_us || out.activity_floor_us != activity_floor_us)
    throw std::invalid_argument("graph samples: the pixel activity is binned or scaled differently from the file's");
  if (out.noise_support_us != rate.support_us || out.noise_window_us != rate.window_us)
    throw std::invalid_argument("graph samples: the noise rate is measured differently from the file's");
  if (out.support_windows_us != support.windows_us || (support.windows() > 0 && out.support_radius != support.radius))
    throw std::invalid_argument("graph samples: the support counts are taken differently from the file's");
  const std::size_t windows = support.windows();
  MeasureSpec spec;
  spec.noise_rate = spec.event_rate = true;
  spec.rate = rate;
  spec.support = support;
  spec.activity_bin_us = activity_bin_us;
  spec.activity_floor_us = activity_floor_us;
  StreamMeter meter(reader.geometry(), spec);
  EventMeasures measures, unused;
  std::vector<std::uint8_t> chosen_counts;
  NeighbourhoodIndex index(reader.geometry(), window);
  const GraphBuilder builder(window);
  GraphBatch batch;
  batch.reset(window.N_max, chosen.size());
  std::vector<Neighbour> neighbours;
  std::vector<std::uint8_t> labels;
  std::vector<float> chosen_rates, chosen_event_rates, chosen_activity;
  EventChunk chunk;
  std::uint64_t position = 0;
  std::size_t next = 0;
  while (next < chosen.size() && reader.read(chunk)) {
    if (!chunk.has_labels()) throw std::invalid_argument("graph samples need a labelled stream");
    meter.measure(chunk.events, {}, measures, unused);
    for (std::size_t i = 0; i < chunk.size(); ++i, ++position) {
      const Event& e = chunk.events[i];
      if (next < chosen.size() && chosen[next] == position) {
        index.query(e, neighbours);
        builder.append(batch, e, neighbours);
        labels.push_back(chunk.labels[i]);
        chosen_rates.push_back(measures.noise_rate[i]);
        chosen_event_rates.push_back(measures.event_rate[i]);
        chosen_activity.push_back(measures.activity_own[i]);
        chosen_activity.push_back(measures.activity_around[i]);
        chosen_counts.insert(chosen_counts.end(), measures.support_counts.begin() + static_cast<std::ptrdiff_t>(i * windows),
                             measures.support_counts.begin() + static_cast<std::ptrdiff_t>((i + 1) * windows));
        ++next;
      }
      index.insert(e);
    }
  }
  if (next < chosen.size()) throw std::invalid_argument("graph samples: the stream ended before its chosen events");
  // The split, per class, so that train and test stay balanced.
  std::vector<std::uint8_t> split(chosen.size(), 1);
  std::mt19937_64 rng(seed ^ 0x5b11ULL);
  for (const std::uint8_t cls : {std::uint8_t{kReal}, std::uint8_t{kNoise}}) {
    std::vector<std::size_t> members;
    for (std::size_t i = 0; i < labels.size(); ++i)
      if (labels[i] == cls) members.push_back(i);
    std::shuffle(members.begin(), members.end(), rng);
    const auto train = static_cast<std::size_t>(train_fraction * static_cast<double>(members.size()) + 0.5);
    for (std::size_t m = 0; m < train && m < members.size(); ++m) split[members[m]] = 0;
  }
  const auto n_max = static_cast<std::size_t>(window.N_max);
  for (std::size_t s = 0; s < chosen.size(); ++s) {
    for (std::size_t j = 0; j < n_max; ++j) {
      out.x.push_back(batch.x(static_cast<int>(j), s));
      out.y.push_back(batch.y(static_cast<int>(j), s));
      out.t.push_back(batch.t(static_cast<int>(j), s));
      out.p.push_back(static_cast<std::uint8_t>(batch.p(static_cast<int>(j), s)));
    }
    out.nodes.push_back(batch.nodes[s]);
    out.label.push_back(labels[s]);
    out.split.push_back(split[s]);
    out.scene.push_back(scene);
    out.event_index.push_back(chosen[s]);
    out.noise_rate.push_back(chosen_rates[s]);
  }
  out.support_counts.insert(out.support_counts.end(), chosen_counts.begin(), chosen_counts.end());
  out.event_rate.insert(out.event_rate.end(), chosen_event_rates.begin(), chosen_event_rates.end());
  out.activity.insert(out.activity.end(), chosen_activity.begin(), chosen_activity.end());
}

std::vector<float> score_graph_samples(const GnnTransformer& model, const GraphSamples& samples, std::vector<float>* logit_diff) {
  const ModelSpec& spec = model.spec();
  if (spec.N_max != samples.N_max || spec.L != samples.L || spec.T_us != samples.T_us)
    throw std::invalid_argument("the samples' window (L " + std::to_string(samples.L) + ", T " + std::to_string(samples.T_us) + " us, N_max " +
                                std::to_string(samples.N_max) + ") is not the model's");
  if (spec.polarity && samples.p.empty()) throw std::invalid_argument("the model takes polarity and these samples have none (an older file: rebuild it)");
  if (spec.calibration) {
    if (samples.noise_rate.empty())
      throw std::invalid_argument("the model is noise-calibrated and these samples have no noise rate (an older file: rebuild it)");
    if (samples.noise_support_us != spec.calibration->rate.support_us || samples.noise_window_us != spec.calibration->rate.window_us)
      throw std::invalid_argument("the samples' noise rate is measured differently (support " + std::to_string(samples.noise_support_us) + " us, window " +
                                  std::to_string(samples.noise_window_us) + " us) from the model's calibration");
    const SupportCountParams& support = spec.calibration->support;
    if (support.windows() > 0 && (samples.support_windows_us != support.windows_us || samples.support_radius != support.radius))
      throw std::invalid_argument(samples.support_windows_us.empty()
                                      ? "the model is calibrated with support counts and these samples have none (rebuild them with `evdenoise dataset build`)"
                                      : "the samples' support counts are taken over another square or other windows than the model's calibration");
  }
  if (spec.stream_inputs) {
    const MeasureSpec& m = spec.stream_inputs->measures;
    if (samples.noise_rate.empty() || samples.event_rate.empty() || samples.activity.empty() || samples.support_windows_us.empty())
      throw std::invalid_argument("the model takes stream inputs and these samples lack rates, pixel activity or support counts (rebuild them with `evdenoise dataset build`)");
    if (samples.noise_support_us != m.rate.support_us || samples.noise_window_us != m.rate.window_us || samples.support_radius != m.support.radius ||
        samples.support_windows_us != m.support.windows_us || samples.activity_bin_us != m.activity_bin_us ||
        samples.activity_floor_us != m.activity_floor_us)
      throw std::invalid_argument("the samples' stream measures are taken otherwise (rate, square, windows, activity bins or scaling) than the model's stream inputs");
  }
  const std::size_t windows = spec.stream_inputs ? spec.stream_inputs->measures.support.windows() : spec.calibration ? spec.calibration->support.windows() : 0;
  constexpr std::size_t kBatch = 4096;
  std::vector<float> p(samples.size());
  GraphBatch batch;
  const auto N = static_cast<std::size_t>(samples.N_max);
  for (std::size_t first = 0; first < samples.size(); first += kBatch) {
    const std::size_t n = std::min(kBatch, samples.size() - first);
    batch.reset(samples.N_max, n, windows);
    batch.size = n;
    for (std::size_t e = 0; e < n; ++e) {
      batch.nodes[e] = samples.nodes[first + e];
      for (std::size_t d = 0; d < windows; ++d) batch.support_counts[d * batch.capacity + e] = samples.support_counts[(first + e) * windows + d];
      if (!samples.noise_rate.empty()) batch.noise_rate[e] = samples.noise_rate[first + e];
      if (!samples.event_rate.empty()) batch.event_rate[e] = samples.event_rate[first + e];
      if (!samples.activity.empty()) {
        batch.activity_own[e] = samples.activity[2 * (first + e)];
        batch.activity_around[e] = samples.activity[2 * (first + e) + 1];
      }
      for (std::size_t j = 0; j < N; ++j) {
        batch.x(static_cast<int>(j), e) = samples.x[(first + e) * N + j];
        batch.y(static_cast<int>(j), e) = samples.y[(first + e) * N + j];
        batch.t(static_cast<int>(j), e) = samples.t[(first + e) * N + j];
        if (!samples.p.empty()) batch.p(static_cast<int>(j), e) = samples.p[(first + e) * N + j];
      }
    }
    if (logit_diff) {
      GnnTransformer::Trace trace;
      trace.h.resize(n * static_cast<std::size_t>(spec.width()));
      trace.logits.resize(2 * n);
      model.score(batch, p.data() + first, &trace);
      logit_diff->resize(samples.size());
      for (std::size_t e = 0; e < n; ++e) (*logit_diff)[first + e] = trace.logits[2 * e + 1] - trace.logits[2 * e];
    } else {
      model.score(batch, p.data() + first);
    }
  }
  return p;
}

}  // namespace evd
