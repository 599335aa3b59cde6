// How well a denoiser did, per event, with labels (baselines.md, Metrics): the confusion counts,
// the paper's measures and the field's, ROC curves and their AUC, and E-MLB's no-reference ESR.
// Positive class = real activity. A measure whose denominator is zero is undefined: std::nullopt
// (printed "undefined"), never a division by zero or a made-up 0 or 1.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <evdenoise/event.hpp>

namespace evd {

struct Confusion {
  std::uint64_t tp = 0, fp = 0, tn = 0, fn = 0;  // real kept, noise kept, noise removed, real removed
  void add(bool real, bool kept) { ++(real ? (kept ? tp : fn) : (kept ? fp : tn)); }
  std::uint64_t total() const { return tp + fp + tn + fn; }
  Confusion& operator+=(const Confusion& o) {
    tp += o.tp, fp += o.fp, tn += o.tn, fn += o.fn;
    return *this;
  }
};

using Measure = std::optional<double>;  // nullopt: undefined (a zero denominator)
// A measure as text: printf `format` of its value ("%.4f"), or "undefined"; percent() as "87.25%".
std::string measure_text(const Measure& m, const char* format = "%.4f");
std::string percent(const Measure& m);

struct Measures {
  // The paper's: accuracy (TP+TN)/all; SR = TP/(TP+FP); NR = FN/(TN+FN); SNR = TP/FN, as the
  // paper defines it.
  Measure accuracy, sr, nr, paper_snr;
  // (TPR + TNR) / 2: accuracy as if both classes were as many (the measure of a whole stream,
  // mostly noise or mostly signal; on the paper's balanced sets it is the accuracy).
  Measure balanced_accuracy;
  // The field's: TPR = TP/(TP+FN); TNR = TN/(TN+FP); FPR = 1 - TNR; F1; outSNR = TP/FP (jAER);
  // SNR in dB = 10 log10(TP/FP) (DVSCLEAN).
  Measure tpr, tnr, fpr, f1, out_snr, snr_db;
};
Measures measures(const Confusion& c);

// Confusion per time window [start + k width, start + (k + 1) width), for the paper's
// continuous-stream protocol (SR and NR every 10 ms, or 5 ms in low light). Events before the
// start are not counted; windows no event fell in stay empty (their measures undefined).
class WindowedConfusion {
 public:
  WindowedConfusion(std::int64_t start_us, std::int64_t width_us);
  void add(std::int64_t t, bool real, bool kept);
  const std::vector<Confusion>& windows() const { return windows_; }
  std::int64_t start_us() const { return start_us_; }
  std::int64_t width_us() const { return width_us_; }

 private:
  std::int64_t start_us_, width_us_;
  std::vector<Confusion> windows_;
};

struct RocPoint {
  double fpr, tpr;
};
enum class RocKind {
  score_sweep,     // a score threshold swept over every distinct score (learned models)
  parameter_sweep  // one point per parameter setting of a rule filter
};
struct Roc {
  RocKind kind;
  std::vector<RocPoint> points;  // by FPR, then TPR, from (0,0) to (1,1)
  Measure auc;                   // trapezoids; undefined without both classes
};
// Keeps an event when score >= threshold, for every threshold; ties move together.
Roc roc_from_scores(std::span<const float> scores, std::span<const std::uint8_t> labels);
// One filter's confusion per parameter setting; the curve is closed to (0,0) and (1,1).
Roc roc_from_settings(std::span<const Confusion> settings);

// E-MLB's event structural ratio of a stream (no labels): per slice of `slice` events,
// sqrt([sum n_i(n_i - 1) / (N(N - 1))] * [K - sum (1 - M/N)^n_i]) with n_i the events of pixel i,
// K the pixel count, M = floor(2N/3); the mean over whole slices. Undefined with no whole slice.
Measure esr(std::span<const Event> events, const Geometry& geometry, std::size_t slice = 30'000);

}  // namespace evd
