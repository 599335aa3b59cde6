// Once warm, the denoiser allocates nothing per chunk (issue 14): chunks, the shards' parts and
// their batches, the scores and the shared pointers' control blocks all come back to pools. A
// program of its own, because it counts every operator new of the process.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cstdlib>
#include <new>

#include <evdenoise/denoiser.hpp>
#include <evdenoise/event_filter.hpp>
#include "tests/support.hpp"

namespace {
std::atomic<std::uint64_t> news{0};

void* counted(std::size_t n, std::size_t align) {
  news.fetch_add(1, std::memory_order_relaxed);
  const std::size_t size = n == 0 ? 1 : n;
  void* p = align <= alignof(std::max_align_t) ? std::malloc(size) : std::aligned_alloc(align, (size + align - 1) / align * align);
  if (!p) throw std::bad_alloc();
  return p;
}
}  // namespace

void* operator new(std::size_t n) { return counted(n, alignof(std::max_align_t)); }
void* operator new[](std::size_t n) { return counted(n, alignof(std::max_align_t)); }
void* operator new(std::size_t n, std::align_val_t a) { return counted(n, static_cast<std::size_t>(a)); }
void* operator new[](std::size_t n, std::align_val_t a) { return counted(n, static_cast<std::size_t>(a)); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

namespace evd {
namespace {

// The shipped model (stream inputs, probes, the in-order operating point) on two threads, and
// a classical filter, each fed the same slices over and over with time moving on, decisions
// pulled after every push.
// Returns the allocations of 1000 chunks after 6000 to warm up: the quietest of five such windows
// in a row. A pool still grows to a new high-water mark now and then when other work slows the
// threads (bursts of about a hundred allocations in a window, seen with the CPUs busy), while one
// allocation per chunk would put a thousand into every window.
std::uint64_t allocations_per_thousand_chunks(Denoiser& denoiser, const EventChunk& slice, std::size_t chunk_events) {
  std::vector<Event> events = slice.events;
  std::vector<Decision> decisions;
  decisions.reserve(1 << 16);
  const std::int64_t period = slice.events.back().t - slice.events.front().t + 1;
  std::int64_t loop = 0;
  const auto feed = [&](std::size_t chunks) {
    for (std::size_t pushed = 0; pushed < chunks * chunk_events; pushed += events.size(), ++loop) {
      for (std::size_t i = 0; i < events.size(); ++i) events[i].t = slice.events[i].t + loop * period;
      denoiser.push(events);
      decisions.clear();
      denoiser.pull(decisions);
    }
  };
  feed(6000);  // warm: every pool at the size the stream needs
  std::array<std::uint64_t, 5> windows{};
  for (auto& during : windows) {
    const std::uint64_t before = news.load();
    feed(1000);
    during = news.load() - before;
  }
  denoiser.flush();
  decisions.clear();
  denoiser.pull(decisions);
  return *std::min_element(windows.begin(), windows.end());
}

TEST(DenoiserAllocation, TheShippedModelAllocatesNothingPerChunkOnceWarm) {
  const auto model = load_model(EVD_SOURCE_DIR "/data/models/default.safetensors");
  const Geometry g{346, 260};
  const EventChunk slice = test::random_stream(g, 4096, 0, 3, false);
  DenoiserConfig config{.geometry = g, .batch_size = 64, .threads = 2};
  Denoiser denoiser(model, config);
  // Chunks are 4 x batch_size x shards events under block. One allocation per chunk would be
  // 1000; a queue's storage may still grow now and then.
  EXPECT_LT(allocations_per_thousand_chunks(denoiser, slice, 4 * 64 * 2), 10u);
}

TEST(DenoiserAllocation, AFilterAllocatesNothingPerChunkOnceWarm) {
  const Geometry g{346, 260};
  const EventChunk slice = test::random_stream(g, 4096, 0, 4, false);
  Denoiser denoiser(make_filter("stcf", g), DenoiserConfig{.geometry = g, .batch_size = 64, .threads = 2});
  EXPECT_LT(allocations_per_thousand_chunks(denoiser, slice, 4 * 64), 10u);
}

}  // namespace
}  // namespace evd
