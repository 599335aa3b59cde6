// `evdenoise label kogtl IN OUT`: KoGTL labels (the paper's Section III-A) for a recording with
// APS frames, or for a simulated one with frames beside it; against the labels the input already
// has (a simulation's truth), the precision and recall of "real".
#include <cstdio>
#include <filesystem>
#include <spdlog/spdlog.h>

#include "app/command_homes.hpp"
#include "app/commands.hpp"
#include "app/progress.hpp"
#include "app/reader_flags.hpp"
#include "io/frame_source.hpp"
#include <evdenoise/reader.hpp>
#include <evdenoise/writer.hpp>
#include "stages/kogtl.hpp"

namespace evd::app {

Runner add_label_command(CLI::App& app) {
  auto* label = app.add_subcommand("label", std::string(summary_of("label")));
  label->require_subcommand(1);
  auto* cmd = label->add_subcommand("kogtl", "KoGTL: events fitted by ICP to the Canny edges of the APS frames; within B px real");
  struct Args {
    std::string in, out, frames;
    KogtlConfig kogtl;
    ReaderFlags reader;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("IN", a->in, "input event file")->required();
  cmd->add_option("OUT", a->out, "labelled output (.h5, .txt, .csv, .aedat, .mat)")->required();
  cmd->add_option("--frames", a->frames,
                  "APS frames: an AEDAT 4.0 file or a folder with index.csv (default: IN itself, or IN.frames/ beside it); "
                  "for a dim run, the good-light run's frames, as the paper does");
  cmd->add_option("--band", a->kogtl.band_px, "B: pixels from an edge that still count as real")->capture_default_str();
  cmd->add_option("--canny-low", a->kogtl.canny_low, "Canny hysteresis low threshold")->capture_default_str();
  cmd->add_option("--canny-high", a->kogtl.canny_high, "Canny hysteresis high threshold")->capture_default_str();
  a->reader.add_to(*cmd);
  return [a]() {
    require_label_format(a->out);
    std::string frames_from = a->frames;
    if (frames_from.empty()) frames_from = std::filesystem::is_directory(a->in + ".frames") ? a->in + ".frames" : a->in;
    std::vector<ApsFrame> frames;
    try {
      frames = load_frames(frames_from);
    } catch (const FormatError& e) {
      throw CLI::ValidationError("--frames", std::string("KoGTL needs APS frames: ") + e.what());
    }
    auto reader = open_reader(a->in, a->reader.options());
    KogtlLabeller kogtl(reader->geometry(), std::move(frames), a->kogtl);
    WriterOptions wo;
    wo.geometry = reader->geometry();
    auto writer = open_writer(a->out, wo);
    Progress progress("labelling", reader->file_size());
    // The input's own labels, in order, to score KoGTL's against when there are any.
    std::vector<std::uint8_t> truth;
    std::uint64_t checked = 0, tp = 0, fp = 0, fn = 0, real = 0;
    const auto score = [&](const EventChunk& labelled) {
      for (std::size_t i = 0; i < labelled.size(); ++i) {
        real += labelled.labels[i] == kReal;
        if (checked >= truth.size()) continue;
        const bool said = labelled.labels[i] == kReal, is = truth[checked++] == kReal;
        tp += said && is;
        fp += said && !is;
        fn += !said && is;
      }
    };
    EventChunk chunk, labelled;
    bool with_truth = true;
    int status = 0;
    try {
      while (reader->read(chunk)) {
        with_truth = with_truth && chunk.has_labels();
        if (with_truth) truth.insert(truth.end(), chunk.labels.begin(), chunk.labels.end());
        labelled.clear();
        kogtl.label(chunk, labelled);
        score(labelled);
        writer->write(labelled);
        progress.update(reader->bytes_read(), writer->events_written());
      }
    } catch (const FormatError& e) {
      progress.finish();
      spdlog::error("{}", e.what());
      spdlog::error("the events before the fault are labelled");
      status = 2;
    }
    labelled.clear();
    kogtl.finish(labelled);
    score(labelled);
    writer->write(labelled);
    writer->close();
    progress.finish();
    const std::uint64_t n = writer->events_written();
    const KogtlStats& s = kogtl.stats();
    std::printf("%s -> %s: %llu events, %llu real (%.1f%%), %llu noise; B = %.1f px; %llu frame intervals, %llu moved by ICP (mean %.2f px)\n",
                a->in.c_str(), a->out.c_str(), static_cast<unsigned long long>(n), static_cast<unsigned long long>(real),
                n ? 100.0 * static_cast<double>(real) / static_cast<double>(n) : 0.0, static_cast<unsigned long long>(n - real), a->kogtl.band_px,
                static_cast<unsigned long long>(s.intervals), static_cast<unsigned long long>(s.fitted), s.mean_shift_px);
    if (with_truth && checked > 0)
      std::printf("against the input's labels: precision of real %.3f, recall of real %.3f (TP %llu, FP %llu, FN %llu)\n",
                  tp + fp ? static_cast<double>(tp) / static_cast<double>(tp + fp) : 0.0,
                  tp + fn ? static_cast<double>(tp) / static_cast<double>(tp + fn) : 0.0, static_cast<unsigned long long>(tp),
                  static_cast<unsigned long long>(fp), static_cast<unsigned long long>(fn));
    return status;
  };
}

}  // namespace evd::app
