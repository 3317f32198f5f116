#include "render/image.h"

#include <png.h>

#include <algorithm>
#include <cstring>
#include <filesystem>

#include "core/atomic_file.h"
#include "core/error.h"

namespace cb::render {

Image::Image(int w, int h, uint32_t fill_rgba) : width(w), height(h) {
  rgba.resize(static_cast<size_t>(w) * h * 4);
  const uint8_t px[4] = {static_cast<uint8_t>(fill_rgba >> 24), static_cast<uint8_t>(fill_rgba >> 16),
                         static_cast<uint8_t>(fill_rgba >> 8), static_cast<uint8_t>(fill_rgba)};
  for (size_t i = 0; i < rgba.size(); i += 4) std::memcpy(&rgba[i], px, 4);
}

void WritePng(const Image& image, const std::string& path) {
  if (image.empty()) throw InputError(path, "", "refusing to write an empty image");
  png_image png;
  std::memset(&png, 0, sizeof(png));
  png.version = PNG_IMAGE_VERSION;
  png.width = static_cast<png_uint_32>(image.width);
  png.height = static_cast<png_uint_32>(image.height);
  png.format = PNG_FORMAT_RGBA;
  // Encode to memory, then write atomically (a reader never sees half a PNG).
  png_alloc_size_t size = 0;
  if (!png_image_write_to_memory(&png, nullptr, &size, 0, image.rgba.data(), 0, nullptr))
    throw InputError(path, "", std::string("PNG encoding failed: ") + png.message);
  std::string bytes(size, '\0');
  if (!png_image_write_to_memory(&png, bytes.data(), &size, 0, image.rgba.data(), 0, nullptr))
    throw InputError(path, "", std::string("PNG encoding failed: ") + png.message);
  bytes.resize(size);
  const std::filesystem::path p(path);
  if (p.has_parent_path()) std::filesystem::create_directories(p.parent_path());
  WriteFileAtomic(p, bytes);
}

Image ReadPng(const std::string& path) {
  png_image png;
  std::memset(&png, 0, sizeof(png));
  png.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&png, path.c_str()))
    throw InputError(path, "", std::string("cannot read PNG: ") + png.message);
  png.format = PNG_FORMAT_RGBA;
  Image image(static_cast<int>(png.width), static_cast<int>(png.height));
  if (!png_image_finish_read(&png, nullptr, image.rgba.data(), 0, nullptr)) {
    png_image_free(&png);
    throw InputError(path, "", std::string("cannot decode PNG: ") + png.message);
  }
  return image;
}

Image Tile(const std::vector<Image>& images, int columns, int gap_px, uint32_t gap_rgba) {
  if (images.empty()) return {};
  if (images.size() == 1) return images[0];
  columns = std::max(1, std::min<int>(columns, static_cast<int>(images.size())));
  const int rows = (static_cast<int>(images.size()) + columns - 1) / columns;
  int cw = 0, ch = 0;
  for (const auto& im : images) {
    cw = std::max(cw, im.width);
    ch = std::max(ch, im.height);
  }
  Image out(columns * cw + (columns - 1) * gap_px, rows * ch + (rows - 1) * gap_px, gap_rgba);
  for (size_t n = 0; n < images.size(); ++n) {
    const int x0 = static_cast<int>(n % columns) * (cw + gap_px);
    const int y0 = static_cast<int>(n / columns) * (ch + gap_px);
    const Image& im = images[n];
    for (int y = 0; y < im.height; ++y) std::memcpy(out.at(x0, y0 + y), im.at(0, y), static_cast<size_t>(im.width) * 4);
  }
  return out;
}

}  // namespace cb::render
