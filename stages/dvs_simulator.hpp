// A DVS simulator with exact labels: a textured scene seen by a camera that is static or
// translates along a square (right, down, left, up, like the paper's robot-arm runs), under an
// illumination from moonlight to office light. Per pixel: log intensity with a dark current,
// a photoreceptor low-pass whose bandwidth falls with light, ON/OFF thresholds with per-pixel
// mismatch, a refractory period and timestamp jitter, after v2e (Hu, Liu, Delbruck 2021);
// noise: shot noise (Poisson, more in dark pixels, v2e's intensity factor) and leak events
// (periodic ON, jittered), as separate processes whose events are labelled noise. Signal events
// are labelled real. APS frames at a frame rate.
//
// Promises: events in time order; the same configuration and seed give the same events and
// frames; next() gives consecutive slices until the duration is done.
#pragma once

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "io/aps_frames.hpp"
#include <evdenoise/event.hpp>

namespace evd {

// What the light level sets (interpolated in log lux between the levels of light_table()).
struct LightLevel {
  double lux;
  double shot_rate_hz;  // per pixel, in the darkest pixels (bright ones: a quarter of it)
  double leak_rate_hz;  // per pixel
  double cutoff_hz;     // photoreceptor bandwidth for the brightest pixels
  double jitter_us;     // standard deviation of a signal event's timestamp
};
const std::vector<LightLevel>& light_table();
// Throws std::invalid_argument for a level outside the table's range (0.1 to 1000 lux).
LightLevel light_level(double lux);

enum class Motion { static_camera, square };

// A grayscale reflectance image in [0, 1], row-major.
struct Texture {
  int width = 0, height = 0;
  std::vector<float> reflectance;
  float at(int x, int y) const { return reflectance[static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x)]; }
};
// Random rectangles and disks of random reflectance on a mid-gray ground: one per 2,500 pixels
// (at least 8) times `clutter` (below 1 a sparse scene, above 1 a cluttered one).
Texture procedural_texture(int width, int height, std::uint64_t seed, double clutter = 1.0);
// An 8-bit gray image (an APS frame, say) as reflectance, smoothed 3x3.
Texture texture_from_frame(const ApsFrame& frame);

struct SimulatorConfig {
  Geometry geometry{346, 260};
  double lux = 750;
  Motion motion = Motion::square;
  double speed_px_per_s = 60;
  double square_side_px = 30;
  double duration_s = 2;
  double frame_rate_hz = 25;
  double threshold = 0.2;         // ln units (v2e's default)
  double threshold_sigma = 0.03;  // per-pixel mismatch (v2e's default)
  double refractory_us = 100;
  double step_us = 500;           // simulation time step; events are placed within it
  double clutter = 1.0;           // the procedural scene's shapes, relative to one per 2,500 pixels
  std::uint64_t seed = 1;
};

class DvsSimulator {
 public:
  // `texture` must cover the sensor plus the square's side; empty: a procedural one.
  explicit DvsSimulator(const SimulatorConfig& config, Texture texture = {});

  // Replaces `events` with the next 10 ms (labels beside) and appends the frames taken in it to
  // `frames`; false once the duration has been produced.
  bool next(EventChunk& events, std::vector<ApsFrame>& frames);

  // Where sensor pixel (0, 0) sits on the texture at time t (µs from the start).
  void offset_at(double t_us, double& ox, double& oy) const;
  const Texture& texture() const { return texture_; }
  const LightLevel& light() const { return light_; }

 private:
  float reflectance(double sx, double sy) const;  // bilinear
  void step(double t0, double t1);
  void noise(double t0, double t1);
  ApsFrame frame_at(double t_us) const;

  SimulatorConfig config_;
  Texture texture_;
  LightLevel light_;
  std::mt19937_64 rng_;
  double now_us_ = 0, next_frame_us_ = 0;
  std::vector<float> lowpass_, memory_, on_threshold_, off_threshold_, brightness_;
  std::vector<double> last_event_us_, next_leak_us_;
  std::vector<Event> pending_;  // events not yet safe from jitter reordering
  std::vector<std::uint8_t> pending_labels_;
};

}  // namespace evd
