// Compares denoisers on one labelled stream, as the paper and the field do (baselines.md). Every
// method decides the whole stream in order, warm-up included; the protocol says which of its
// decisions are scored:
//   balanced: as many real as noise events, drawn by seed after the warm-up (the paper's sample
//             sets, 50 % real and 50 % noise; by default all of the smaller class);
//   stream:   every event after the warm-up;
//   chosen:   the events the caller names, e.g. a graph-sample file's (the warm-up still applies
//             to the windows, not to them).
// Under both, the events after the warm-up are also counted per time window (the paper's
// continuous-stream SR and NR: 10 ms windows, 5 ms in low light). A stream without labels is
// scored by what needs none: the events kept, and the ESR of the kept stream.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <evdenoise/event.hpp>
#include <evdenoise/denoiser.hpp>
#include "stages/metrics.hpp"

namespace evd {

enum class Protocol { balanced, stream, chosen };

struct LabelledStream {
  Geometry geometry;
  std::vector<Event> events;
  std::vector<std::uint8_t> labels;  // kReal / kNoise, one per event; empty when unknown
};

struct EvaluationOptions {
  Protocol protocol = Protocol::balanced;
  std::int64_t warmup_us = 100'000;  // decided, never scored: filters start with their history filled
  std::int64_t window_us = 10'000;
  std::size_t per_class = 0;         // balanced: events of each class; 0 = all of the smaller class
  std::uint64_t seed = 1;
  std::vector<std::uint64_t> chosen;  // chosen: indices of the scored events
  // chosen: indices of the events a filter's sweep is tuned on (e.g. a graph-sample file's train
  // split, when its test split is scored); empty: the best setting is the best on the scored events.
  std::vector<std::uint64_t> tune_on;
  // Pixels (y * width + x) of hot pixels: the noise events there are counted apart
  // (MethodResult::hot_events, hot_kept).
  std::vector<std::uint32_t> hot_pixels;
};

// What a best setting maximises: the accuracy (the paper's balanced sets, where it equals the
// balanced accuracy) or the balanced accuracy (whole streams, where one class may be most events).
enum class PickBy { accuracy, balanced_accuracy };
Measure pick_measure(const Confusion& c, PickBy by);

struct MethodResult {
  std::string name;                 // as the caller named the method
  std::string settings;             // what decided, every parameter
  Confusion confusion;              // over the scored events
  std::vector<Confusion> windows;   // window k covers [windows_start + k window, + window)
  Roc roc{RocKind::parameter_sweep, {}, std::nullopt};  // a score sweep (the model) or a parameter sweep (filters)
  std::string roc_sweep;            // what was swept: "score", "dt", "period", or "" (none)
  std::vector<double> sweep_values; // a filter's settings of the swept parameter
  std::vector<Confusion> sweep;     // and its confusion at each, over the scored events
  std::vector<Confusion> tune_sweep;  // and over the events it is tuned on (EvaluationOptions::tune_on); else empty
  // Or, per setting, the measure it is tuned by, already reduced over other streams (e.g. the mean
  // balanced accuracy over training recordings); when present it, not tune_sweep, picks the setting.
  std::vector<double> tune_scores;
  PickBy pick_by = PickBy::accuracy;  // what its best setting maximises
  // Hot-pixel events (EvaluationOptions::hot_pixels) among the scored ones, and how many it kept.
  std::uint64_t hot_events = 0, hot_kept = 0;
  std::vector<float> scores;        // the model's p(real) on the scored events, in order
  std::vector<std::uint8_t> score_labels;
  std::vector<std::uint8_t> keep;   // per event of the stream
  std::uint64_t kept = 0;           // of the whole stream
  Measure esr;                      // of the kept events (E-MLB, no labels needed)
  std::uint64_t events = 0;         // decided
  double seconds = 0;               // deciding the whole stream once
  std::string timed_as;             // how `seconds` was measured
};

// One method's results on several streams as one: counts and sweeps added, model scores pooled
// and the ROC redone from them, times added; windows, decisions and ESR are per stream and left
// out. Throws std::invalid_argument when the parts are not the same method.
MethodResult combine(const std::vector<MethodResult>& parts);

// A filter's best setting of its swept parameter: the highest r.pick_by measure on the events it is tuned
// on, those scored unless the result has tune_scores or a tune_sweep (the setting a user tuning on
// that data would pick), with its measure on the scored events. nullopt without a sweep.
struct BestSetting {
  double value, score;
  double tune_score;  // where it was picked: score again when that is the scored events
};
std::optional<BestSetting> best_setting(const MethodResult& r);

class Evaluation {
 public:
  // Throws std::invalid_argument when there is no event after the warm-up, or labels are given
  // but not one per event, or the balanced protocol finds no event of one class.
  Evaluation(const LabelledStream& stream, EvaluationOptions options);

  // A classical filter spec, run directly on one thread (timed), then once per setting of its
  // sweep parameter for the ROC.
  MethodResult filter(const std::string& name, const std::string& spec) const;
  // The model through the streaming pipeline with `config` (timed); the ROC sweeps its score.
  MethodResult model(const std::string& name, const std::string& settings, std::shared_ptr<const GnnTransformer> model,
                     const DenoiserConfig& config) const;

  bool labelled() const { return !stream_.labels.empty(); }
  const std::vector<std::uint8_t>& scored() const { return scored_; }  // 1: this event is scored
  std::size_t scored_count() const { return scored_count_; }
  std::int64_t windows_start_us() const { return windows_start_us_; }
  const EvaluationOptions& options() const { return options_; }

 private:
  Confusion confusion_of(const std::vector<std::uint8_t>& keep, const std::vector<std::uint8_t>& mask) const;
  MethodResult score(std::string name, std::string settings, std::vector<std::uint8_t> keep) const;

  const LabelledStream& stream_;
  EvaluationOptions options_;
  std::vector<std::uint8_t> scored_, tune_;
  std::vector<std::uint8_t> hot_;  // per pixel: 1 at a hot pixel; empty without hot pixels
  std::size_t scored_count_ = 0;
  std::int64_t windows_start_us_ = 0;
};

}  // namespace evd
