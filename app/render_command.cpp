// `evdenoise render IN OUT.png`: the events of a time window as a picture, coloured by polarity,
// by label (--labels), by decision (--decisions FILE from `evdenoise filter`) or by both, over
// black or the nearest APS frame (--frame).
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>

#include "app/command_homes.hpp"
#include "app/commands.hpp"
#include "app/reader_flags.hpp"
#include "io/picture.hpp"
#include <evdenoise/reader.hpp>

namespace evd::app {
namespace {

// The keep flags of a decisions file (`t x y p keep score` per input event), checked against the
// events they belong to.
class DecisionFile {
 public:
  explicit DecisionFile(const std::string& path) : path_(path), in_(path) {
    if (!in_) throw FormatError(path, 0, "cannot open the decisions file");
  }
  bool keep(std::uint64_t index, const Event& e) {
    std::string line;
    do {
      if (!std::getline(in_, line)) throw FormatError(path_, line_, "ends at event " + std::to_string(index) + " of the recording");
      ++line_;
    } while (!line.empty() && line[0] == '#');
    std::istringstream fields(line);
    long long t;
    int x, y, p, keep;
    if (!(fields >> t >> x >> y >> p >> keep)) throw FormatError(path_, line_, "is not 't x y p keep score'");
    if (t != e.t || x != e.x || y != e.y) throw FormatError(path_, line_, "is not the recording's event " + std::to_string(index) + " (t x y differ)");
    return keep != 0;
  }

 private:
  std::string path_;
  std::ifstream in_;
  std::uint64_t line_ = 0;
};

}  // namespace

Runner add_render_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("render", std::string(summary_of("render")));
  struct Args {
    std::string in, out, decisions;
    bool labels = false, frame = false;
    double from_ms = 0, window_ms = 30;
    int scale = 2;
    ReaderFlags reader;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("IN", a->in, "input event file")->required();
  cmd->add_option("OUT", a->out, "output PNG")->required();
  cmd->add_flag("--labels", a->labels, "colour by label: real green, noise red");
  cmd->add_option("--decisions", a->decisions, "colour by decision, from `evdenoise filter --decisions`: kept white, removed red");
  cmd->add_option("--from", a->from_ms, "start of the window, ms after the first event")->check(CLI::NonNegativeNumber)->capture_default_str();
  cmd->add_option("--window", a->window_ms, "length of the window, ms")->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_flag("--frame", a->frame, "draw over the APS frame nearest the window's middle (AEDAT 4.0)");
  cmd->add_option("--scale", a->scale, "output pixels per sensor pixel")->check(CLI::Range(1, 16))->capture_default_str();
  a->reader.add_to(*cmd);
  return [a]() {
    auto reader = open_reader(a->in, a->reader.options());
    if (a->frame && reader->format() != Format::aedat4)
      throw CLI::ValidationError("--frame", a->in + " is not an AEDAT 4.0 recording: it holds no APS frames");
    std::unique_ptr<DecisionFile> decisions;
    if (!a->decisions.empty()) decisions = std::make_unique<DecisionFile>(a->decisions);
    std::vector<Event> events;
    std::vector<EventClass> classes;
    EventChunk chunk;
    std::uint64_t index = 0;
    std::int64_t first = 0, begin = 0, end = 0;
    bool any = false;
    while (reader->read(chunk)) {
      if (a->labels && !chunk.empty() && !chunk.has_labels()) throw CLI::ValidationError("--labels", a->in + " has no labels");
      for (std::size_t i = 0; i < chunk.size(); ++i, ++index) {
        const Event& e = chunk.events[i];
        if (!any) {
          any = true;
          first = e.t;
          begin = first + static_cast<std::int64_t>(a->from_ms * 1000);
          end = begin + static_cast<std::int64_t>(a->window_ms * 1000);
        }
        // Every decision line is read, so that a decisions file that is not this recording's is
        // caught wherever it departs from it.
        const bool keep = decisions ? decisions->keep(index, e) : false;
        if (e.t < begin || e.t >= end) continue;
        events.push_back(e);
        classes.push_back(event_class(e.p, a->labels ? std::optional<bool>(chunk.labels[i] == kReal) : std::nullopt,
                                      decisions ? std::optional<bool>(keep) : std::nullopt));
      }
      if (any && !decisions && chunk.events.back().t >= end) break;
    }
    if (!any) throw CLI::ValidationError("IN", a->in + " holds no events");
    ApsFrame frame;
    bool have_frame = false;
    if (a->frame) {
      const std::int64_t middle = (begin + end) / 2;
      std::int64_t best = 0;
      const std::size_t frames = for_each_aps_frame(a->in, [&](const ApsFrame& f) {
        if (!have_frame || std::llabs(f.t - middle) < best) {
          frame = f;
          best = std::llabs(f.t - middle);
          have_frame = true;
        }
      });
      if (frames == 0) throw CLI::ValidationError("--frame", a->in + " holds no APS frames");
    }
    write_png(a->out, paint_events(reader->geometry(), events, classes, have_frame ? &frame : nullptr, a->scale));
    std::map<EventClass, std::size_t> tally;
    for (const EventClass c : classes) ++tally[c];
    std::printf("%s: %zu events from %.1f to %.1f ms%s", a->out.c_str(), events.size(), a->from_ms, a->from_ms + a->window_ms,
                have_frame ? ", over the nearest APS frame" : "");
    for (const auto& [c, n] : tally) {
      const Rgb rgb = colour_of(c);
      std::printf("; %s %zu (#%02x%02x%02x)", describe(c), n, rgb.r, rgb.g, rgb.b);
    }
    std::printf("\n");
    return 0;
  };
}

}  // namespace evd::app
