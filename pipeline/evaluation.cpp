#include "pipeline/evaluation.hpp"

#include <algorithm>
#include <chrono>
#include <stdexcept>

#include <evdenoise/event_filter.hpp>
#include "stages/graph_sampling.hpp"

namespace evd {

namespace {

constexpr std::size_t kSlice = 4096;  // events per call, as the pipeline hands them over

using Clock = std::chrono::steady_clock;

std::vector<std::uint8_t> run_filter(EventFilter& filter, std::span<const Event> events, std::vector<float>* scores = nullptr) {
  std::vector<std::uint8_t> keep(events.size());
  std::vector<Decision> decisions(kSlice);
  for (std::size_t i = 0; i < events.size(); i += kSlice) {
    const std::size_t n = std::min(kSlice, events.size() - i);
    filter.decide(events.subspan(i, n), std::span<Decision>(decisions.data(), n));
    for (std::size_t k = 0; k < n; ++k) keep[i + k] = decisions[k].keep;
    if (scores)
      for (std::size_t k = 0; k < n; ++k) (*scores)[i + k] = decisions[k].score;
  }
  return keep;
}

}  // namespace

MethodResult combine(const std::vector<MethodResult>& parts) {
  if (parts.empty()) throw std::invalid_argument("nothing to combine");
  MethodResult all;
  all.name = parts.front().name;
  all.settings = parts.front().settings;
  all.roc_sweep = parts.front().roc_sweep;
  all.sweep_values = parts.front().sweep_values;
  all.sweep.assign(all.sweep_values.size(), Confusion{});
  all.tune_sweep.assign(parts.front().tune_sweep.size(), Confusion{});
  all.timed_as = parts.front().timed_as;
  all.pick_by = parts.front().pick_by;
  for (const MethodResult& p : parts) {
    if (p.name != all.name || p.sweep_values != all.sweep_values || p.roc_sweep != all.roc_sweep || p.tune_sweep.size() != all.tune_sweep.size())
      throw std::invalid_argument("results of different methods cannot be combined: " + all.name + ", " + p.name);
    all.confusion += p.confusion;
    for (std::size_t i = 0; i < p.sweep.size(); ++i) all.sweep[i] += p.sweep[i];
    for (std::size_t i = 0; i < p.tune_sweep.size(); ++i) all.tune_sweep[i] += p.tune_sweep[i];
    all.scores.insert(all.scores.end(), p.scores.begin(), p.scores.end());
    all.score_labels.insert(all.score_labels.end(), p.score_labels.begin(), p.score_labels.end());
    all.kept += p.kept;
    all.hot_events += p.hot_events;
    all.hot_kept += p.hot_kept;
    all.events += p.events;
    all.seconds += p.seconds;
  }
  if (all.roc_sweep == "score") all.roc = roc_from_scores(all.scores, all.score_labels);
  else if (!all.sweep.empty()) all.roc = roc_from_settings(all.sweep);
  return all;
}

Measure pick_measure(const Confusion& c, PickBy by) {
  const Measures m = measures(c);
  return by == PickBy::accuracy ? m.accuracy : m.balanced_accuracy;
}

std::optional<BestSetting> best_setting(const MethodResult& r) {
  const PickBy by = r.pick_by;
  const std::vector<Confusion>& tune = r.tune_sweep.empty() ? r.sweep : r.tune_sweep;
  std::optional<BestSetting> best;
  for (std::size_t i = 0; i < r.sweep.size(); ++i) {
    const Measure t = !r.tune_scores.empty() ? (i < r.tune_scores.size() ? Measure(r.tune_scores[i]) : Measure{})
                      : i < tune.size()      ? pick_measure(tune[i], by)
                                             : Measure{};
    const Measure a = pick_measure(r.sweep[i], by);
    if (t && a && (!best || *t > best->tune_score)) best = BestSetting{r.sweep_values[i], *a, *t};
  }
  return best;
}

Evaluation::Evaluation(const LabelledStream& stream, EvaluationOptions options) : stream_(stream), options_(options) {
  if (!stream.labels.empty() && stream.labels.size() != stream.events.size())
    throw std::invalid_argument("evaluation needs one label per event, or none");
  if (stream.events.empty()) throw std::invalid_argument("evaluation needs events");
  if (options.window_us < 1) throw std::invalid_argument("the window must be at least 1 us");
  windows_start_us_ = stream.events.front().t + options.warmup_us;
  const auto first = static_cast<std::uint64_t>(
      std::partition_point(stream.events.begin(), stream.events.end(), [&](const Event& e) { return e.t < windows_start_us_; }) -
      stream.events.begin());
  if (first == stream.events.size())
    throw std::invalid_argument("no event after the warm-up of " + std::to_string(options.warmup_us) + " us");
  scored_.assign(stream.events.size(), 0);
  if (!options.hot_pixels.empty()) {
    const std::size_t pixels = static_cast<std::size_t>(stream.geometry.width) * static_cast<std::size_t>(stream.geometry.height);
    hot_.assign(pixels, 0);
    for (const std::uint32_t p : options.hot_pixels) {
      if (p >= pixels) throw std::invalid_argument("hot pixel " + std::to_string(p) + " is outside the " + stream.geometry.to_string() + " sensor");
      hot_[p] = 1;
    }
  }
  if (!labelled()) return;
  if (options.protocol == Protocol::stream) {
    std::fill(scored_.begin() + static_cast<std::ptrdiff_t>(first), scored_.end(), 1);
  } else if (options.protocol == Protocol::chosen) {
    for (const std::uint64_t i : options.chosen) {
      if (i >= stream.events.size())
        throw std::invalid_argument("chosen event " + std::to_string(i) + " is past the stream's " + std::to_string(stream.events.size()) + " events");
      scored_[i] = 1;
    }
    if (!options.tune_on.empty()) tune_.assign(stream.events.size(), 0);
    for (const std::uint64_t i : options.tune_on) {
      if (i >= stream.events.size())
        throw std::invalid_argument("tuning event " + std::to_string(i) + " is past the stream's " + std::to_string(stream.events.size()) + " events");
      tune_[i] = 1;
    }
  } else {
    const std::size_t per_class = options.per_class ? options.per_class : SIZE_MAX;
    for (const std::uint64_t i : choose_balanced(stream.labels, per_class, options.seed, first)) scored_[i] = 1;
  }
  scored_count_ = static_cast<std::size_t>(std::count(scored_.begin(), scored_.end(), 1));
  if (scored_count_ == 0)
    throw std::invalid_argument(options.protocol == Protocol::chosen ? "no event chosen" : "the protocol finds no event to score after the warm-up");
}

Confusion Evaluation::confusion_of(const std::vector<std::uint8_t>& keep, const std::vector<std::uint8_t>& mask) const {
  Confusion c;
  for (std::size_t i = 0; i < keep.size(); ++i)
    if (mask[i]) c.add(stream_.labels[i] == kReal, keep[i] != 0);
  return c;
}

MethodResult Evaluation::score(std::string name, std::string settings, std::vector<std::uint8_t> keep) const {
  MethodResult r;
  r.name = std::move(name);
  r.settings = std::move(settings);
  std::vector<Event> kept;
  for (std::size_t i = 0; i < keep.size(); ++i)
    if (keep[i]) kept.push_back(stream_.events[i]);
  r.kept = kept.size();
  r.esr = esr(kept, stream_.geometry);
  if (labelled()) {
    r.confusion = confusion_of(keep, scored_);
    WindowedConfusion windows(windows_start_us_, options_.window_us);
    for (std::size_t i = 0; i < keep.size(); ++i) windows.add(stream_.events[i].t, stream_.labels[i] == kReal, keep[i] != 0);
    r.windows = windows.windows();
    if (!hot_.empty())
      for (std::size_t i = 0; i < keep.size(); ++i) {
        const Event& e = stream_.events[i];
        if (!scored_[i] || stream_.labels[i] != kNoise || !stream_.geometry.contains(e.x, e.y)) continue;
        if (hot_[static_cast<std::size_t>(e.y) * static_cast<std::size_t>(stream_.geometry.width) + static_cast<std::size_t>(e.x)]) {
          ++r.hot_events;
          r.hot_kept += keep[i] != 0;
        }
      }
  }
  r.events = keep.size();
  r.keep = std::move(keep);
  return r;
}

MethodResult Evaluation::filter(const std::string& name, const std::string& spec) const {
  auto f = make_filter(spec, stream_.geometry);
  const auto start = Clock::now();
  std::vector<std::uint8_t> keep = run_filter(*f, stream_.events);
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  MethodResult r = score(name, f->describe(), std::move(keep));
  r.seconds = seconds;
  r.timed_as = "the filter alone, one thread";
  if (!labelled()) return r;
  const FilterSweep sweep = filter_sweep(spec, stream_.geometry);
  for (const std::string& s : sweep.specs) {
    const std::vector<std::uint8_t> swept = run_filter(*make_filter(s, stream_.geometry), stream_.events);
    r.sweep.push_back(confusion_of(swept, scored_));
    if (!tune_.empty()) r.tune_sweep.push_back(confusion_of(swept, tune_));
  }
  r.sweep_values = sweep.values;
  r.roc_sweep = sweep.key;
  if (!sweep.specs.empty()) r.roc = roc_from_settings(r.sweep);
  return r;
}

MethodResult Evaluation::model(const std::string& name, const std::string& settings, std::shared_ptr<const GnnTransformer> model,
                               const DenoiserConfig& config) const {
  std::vector<Decision> decisions;
  decisions.reserve(stream_.events.size());
  const auto start = Clock::now();
  {
    Denoiser denoiser(std::move(model), config);
    denoiser.set_callback([&](std::span<const Event>, std::span<const Decision> d) { decisions.insert(decisions.end(), d.begin(), d.end()); });
    const std::span<const Event> events(stream_.events);
    for (std::size_t i = 0; i < events.size(); i += 16 * kSlice) denoiser.push(events.subspan(i, std::min(16 * kSlice, events.size() - i)));
    denoiser.flush();
  }
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  if (decisions.size() != stream_.events.size()) throw std::logic_error("the denoiser lost decisions");
  std::vector<std::uint8_t> keep(decisions.size());
  std::vector<float> scores;
  std::vector<std::uint8_t> labels;
  for (std::size_t i = 0; i < decisions.size(); ++i) {
    keep[i] = decisions[i].keep;
    if (scored_[i]) {
      scores.push_back(decisions[i].score);
      labels.push_back(stream_.labels[i]);
    }
  }
  MethodResult r = score(name, settings, std::move(keep));
  r.seconds = seconds;
  r.timed_as = std::string("the pipeline, ") + (config.mode == Mode::batch ? "batch " + std::to_string(config.batch_size) : "sequential") +
               ", " + std::to_string(config.threads) + " thread" + (config.threads == 1 ? "" : "s");
  if (labelled()) {
    r.roc = roc_from_scores(scores, labels);
    r.roc_sweep = "score";
    r.scores = std::move(scores);
    r.score_labels = std::move(labels);
  }
  return r;
}

}  // namespace evd
