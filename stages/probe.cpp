#include "stages/probe.hpp"

namespace evd {

namespace {

std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

}  // namespace

Event probe_at(std::uint64_t position, std::int64_t t, const Geometry& geometry) {
  const std::uint64_t h = splitmix64(position);
  const auto width = static_cast<std::uint64_t>(geometry.width), height = static_cast<std::uint64_t>(geometry.height);
  const std::uint64_t pixel = (h >> 1) % (width * height);
  return Event{t, static_cast<std::int16_t>(pixel % width), static_cast<std::int16_t>(pixel / width), static_cast<std::uint8_t>(h & 1)};
}

}  // namespace evd
