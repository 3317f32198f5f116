// An RGBA8 image in memory, PNG in and out (libpng's simplified API), and the tiling used for
// side-by-side figures. This is not an image-processing library: no scaling, no text, no colour
// management; rows are stored top to bottom as PNG stores them.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace cb::render {

struct Image {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> rgba;  // width * height * 4 bytes, row 0 at the top

  Image() = default;
  Image(int w, int h, uint32_t fill_rgba = 0xffffffffu);

  bool empty() const { return width == 0 || height == 0; }
  const uint8_t* at(int x, int y) const { return &rgba[(static_cast<size_t>(y) * width + x) * 4]; }
  uint8_t* at(int x, int y) { return &rgba[(static_cast<size_t>(y) * width + x) * 4]; }
  bool operator==(const Image& o) const { return width == o.width && height == o.height && rgba == o.rgba; }
};

/// Writes an 8-bit RGBA PNG, atomically (temporary beside it, then renamed). Throws InputError
/// naming the path when it cannot be written.
void WritePng(const Image& image, const std::string& path);

/// Reads any PNG libpng understands, converted to RGBA8. Throws InputError naming the path.
Image ReadPng(const std::string& path);

/// Places images in a grid, row by row (`columns` per row), separated by `gap_px` of `gap_rgba`.
/// Cells are as large as the largest image; smaller images sit at their cell's top left.
Image Tile(const std::vector<Image>& images, int columns, int gap_px = 4, uint32_t gap_rgba = 0x404040ffu);

}  // namespace cb::render
