#include "io/picture.hpp"

#include <png.h>

#include <algorithm>
#include <cstdio>
#include <memory>

#include <evdenoise/error.hpp>

namespace evd {

void write_png(const std::string& path, const RgbImage& image) {
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> file(std::fopen(path.c_str(), "wb"), &std::fclose);
  if (!file) throw FormatError(path, 0, "cannot create the PNG file");
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!info) {
    png_destroy_write_struct(&png, nullptr);
    throw FormatError(path, 0, "libpng could not start");
  }
  // libpng reports errors by longjmp; nothing with a destructor lives between here and the end.
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    throw FormatError(path, 0, "libpng failed while writing");
  }
  png_init_io(png, file.get());
  png_set_IHDR(png, info, static_cast<png_uint_32>(image.width), static_cast<png_uint_32>(image.height), 8, PNG_COLOR_TYPE_RGB,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  for (int y = 0; y < image.height; ++y)
    png_write_row(png, image.rgb.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(image.width) * 3);
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
}

ApsFrame read_png_gray(const std::string& path) {
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&image, path.c_str()))
    throw FormatError(path, 0, std::string("not a readable PNG: ") + image.message);
  image.format = PNG_FORMAT_GRAY;
  ApsFrame frame;
  frame.width = static_cast<int>(image.width);
  frame.height = static_cast<int>(image.height);
  frame.pixels.resize(PNG_IMAGE_SIZE(image));
  if (!png_image_finish_read(&image, nullptr, frame.pixels.data(), 0, nullptr)) {
    const std::string why = image.message;
    png_image_free(&image);
    throw FormatError(path, 0, "PNG decoding failed: " + why);
  }
  return frame;
}

EventClass event_class(std::uint8_t polarity, std::optional<bool> real, std::optional<bool> kept) {
  if (real && kept) return *real ? (*kept ? EventClass::real_kept : EventClass::real_removed) : (*kept ? EventClass::noise_kept : EventClass::noise_removed);
  if (real) return *real ? EventClass::real : EventClass::noise;
  if (kept) return *kept ? EventClass::kept : EventClass::removed;
  return polarity ? EventClass::on : EventClass::off;
}

Rgb colour_of(EventClass c) {
  switch (c) {
    case EventClass::on: return {255, 255, 255};
    case EventClass::off: return {80, 140, 255};
    case EventClass::real: return {60, 220, 60};
    case EventClass::noise: return {230, 40, 40};
    case EventClass::kept: return {255, 255, 255};
    case EventClass::removed: return {230, 40, 40};
    case EventClass::real_kept: return {60, 220, 60};
    case EventClass::real_removed: return {255, 200, 0};
    case EventClass::noise_kept: return {230, 40, 40};
    case EventClass::noise_removed: return {90, 90, 90};
  }
  return {255, 0, 255};
}

const char* describe(EventClass c) {
  switch (c) {
    case EventClass::on: return "ON";
    case EventClass::off: return "OFF";
    case EventClass::real: return "real";
    case EventClass::noise: return "noise";
    case EventClass::kept: return "kept";
    case EventClass::removed: return "removed";
    case EventClass::real_kept: return "real kept (TP)";
    case EventClass::real_removed: return "real removed (FN)";
    case EventClass::noise_kept: return "noise kept (FP)";
    case EventClass::noise_removed: return "noise removed (TN)";
  }
  return "?";
}

RgbImage paint_events(const Geometry& geometry, std::span<const Event> events, std::span<const EventClass> classes,
                      const ApsFrame* background, int scale) {
  scale = std::max(1, scale);
  RgbImage image(geometry.width * scale, geometry.height * scale);
  if (background && background->width > 0) {
    for (int y = 0; y < image.height; ++y)
      for (int x = 0; x < image.width; ++x) {
        const int fx = x / scale - background->position_x, fy = y / scale - background->position_y;
        if (fx < 0 || fy < 0 || fx >= background->width || fy >= background->height) continue;
        // Dimmed to leave the events readable on top.
        const auto g = static_cast<std::uint8_t>(background->pixels[static_cast<std::size_t>(fy) * static_cast<std::size_t>(background->width) + static_cast<std::size_t>(fx)] * 3 / 5);
        std::uint8_t* px = image.at(x, y);
        px[0] = px[1] = px[2] = g;
      }
  }
  for (std::size_t i = 0; i < events.size() && i < classes.size(); ++i) {
    const Event& e = events[i];
    if (!geometry.contains(e.x, e.y)) continue;
    const Rgb c = colour_of(classes[i]);
    for (int dy = 0; dy < scale; ++dy)
      for (int dx = 0; dx < scale; ++dx) {
        std::uint8_t* px = image.at(e.x * scale + dx, e.y * scale + dy);
        px[0] = c.r;
        px[1] = c.g;
        px[2] = c.b;
      }
  }
  return image;
}

}  // namespace evd
