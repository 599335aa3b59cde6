// Noise of known rate merged into a recording, labelled (baselines.md, DND21-style injection):
// shot noise (Poisson per pixel, ON and OFF alike likely, per-pixel rates spread log-normally),
// leak noise (one ON event per pixel per period, random phase, jittered period), hot pixels
// (a few pixels firing Poisson at high rates, each of either polarity or of one of its own) and
// recorded noise (the events of a noise-only recording, tiled over the sensor and looped in time).
//
// Promises: the output is the input with noise events merged in time order (a noise event at
// the same microsecond as a recorded one comes after it); every recorded event is kept, with its
// own label if the input has labels (and NoiseSpec::ignore_input_labels is off) and kReal otherwise; injected events are kNoise. Noise
// covers the recording's span, from its first event to its last. The output depends only on
// the seed and the input events, not on how the input is cut into chunks. Streaming: memory
// does not grow with the recording.
#pragma once

#include <cstdint>
#include <queue>
#include <random>
#include <vector>

#include <evdenoise/event.hpp>

#include "stages/pixel_poisson.hpp"

namespace evd {

struct NoiseSpec {
  double shot_rate_hz = 5.0;         // per pixel, averaged over the sensor
  double rate_spread_decades = 0.5;  // standard deviation of log10 of a pixel's shot rate (jAER: 0.5)
  double leak_rate_hz = 0.0;         // per pixel
  double leak_jitter = 0.2;          // standard deviation of a leak period, as a fraction of it
  int hot_pixels = 0;
  double hot_rate_hz = 300.0;        // each hot pixel; with hot_rate_max_hz, the lowest rate
  // Above hot_rate_hz: each hot pixel's rate drawn log-uniformly in [hot_rate_hz, hot_rate_max_hz].
  double hot_rate_max_hz = 0.0;
  // Each hot pixel fires with one polarity of its own (drawn at random) rather than either.
  bool hot_fixed_polarity = false;
  // Every recorded event labelled real, whatever labels the input has (labels that mean something
  // else, e.g. DOMEL's foreground/background).
  bool ignore_input_labels = false;
  std::uint64_t seed = 1;
};

// The sensor's own noise, taken from a recording of it with no scene (a covered lens, a blank
// wall): its events, with its geometry. Tiled over a larger sensor (each tile shifted in time by
// its own offset, so that tiles are not copies at once) or cropped to a smaller one, and looped
// over the recording it is merged into; `keep` thins it (a seeded fraction of its events).
struct RecordedNoise {
  Geometry geometry;
  std::vector<Event> events;  // in time order
  double keep = 1.0;
};

struct NoiseCounts {
  std::uint64_t recorded = 0, shot_on = 0, shot_off = 0, leak = 0, hot = 0, transplanted = 0;
  std::uint64_t injected() const { return shot_on + shot_off + leak + hot + transplanted; }
};

class NoiseInjector {
 public:
  // Throws std::invalid_argument for a negative or non-finite rate, spread or jitter, a maximum
  // hot rate below the minimum, more hot pixels than the sensor has, or recorded noise without
  // events, out of its geometry, out of time order or with `keep` outside (0, 1].
  NoiseInjector(const Geometry& geometry, const NoiseSpec& spec, RecordedNoise recorded = {});

  // Replaces `out` with the events of `in` and the noise up to its last event.
  void inject(const EventChunk& in, EventChunk& out);

  const NoiseCounts& counts() const { return counts_; }
  const std::vector<std::uint32_t>& hot_pixels() const { return hot_; }  // y * width + x
  double hot_rate_hz(std::size_t i) const { return hot_rate_.empty() ? spec_.hot_rate_hz : hot_rate_[i]; }  // of hot_pixels()[i]
  int hot_polarity(std::size_t i) const { return hot_polarity_.empty() ? -1 : hot_polarity_[i]; }  // 0, 1, or -1: either
  double shot_rate_hz(std::uint32_t pixel) const { return shot_rate_[pixel]; }

 private:
  enum class Source : std::uint8_t { shot, hot, leak };
  struct Pending {  // one leak pixel's next event, in the queue
    double t_us;
    std::uint32_t pixel;
    friend bool operator>(const Pending& a, const Pending& b) { return a.t_us != b.t_us ? a.t_us > b.t_us : a.pixel > b.pixel; }
  };
  void start(std::int64_t t0);
  double next_leak_period_us();
  // The next noise event strictly before `until` (microseconds), if any.
  bool next_before(double until, Event& e);

  Geometry geometry_;
  NoiseSpec spec_;
  std::mt19937_64 rng_;
  std::vector<double> shot_rate_;
  PixelPoisson shot_;  // over all pixels, by their rates
  std::vector<std::uint32_t> hot_;
  std::vector<double> hot_rate_;             // per hot pixel when the rates differ; else empty
  std::vector<std::int8_t> hot_polarity_;    // per hot pixel with fixed polarities; else empty
  PixelPoisson hot_process_;  // over the hot pixels (indices into hot_)
  RecordedNoise recorded_;
  double recorded_span_us_ = 0;  // one loop of the recording
  // Each tile of the recorded noise plays the recording looped, shifted by its own offset; the
  // queue holds each tile's next event.
  struct Tile {
    int dx, dy;          // where the recording's (0, 0) lands on the sensor
    double shift_us;     // the tile starts this far into the recording
  };
  std::vector<Tile> tiles_;
  struct Cursor {
    double t_us;
    std::size_t tile, event;
    std::uint64_t loop;
    friend bool operator>(const Cursor& a, const Cursor& b) { return a.t_us != b.t_us ? a.t_us > b.t_us : a.tile > b.tile; }
  };
  std::priority_queue<Cursor, std::vector<Cursor>, std::greater<>> cursors_;
  double cursor_time(const Cursor& c) const;
  double origin_us_ = 0;
  bool started_ = false;
  double next_shot_ = 0, next_hot_ = 0;  // continuous times, microseconds
  std::priority_queue<Pending, std::vector<Pending>, std::greater<>> leaks_;
  NoiseCounts counts_;
};

}  // namespace evd
