#pragma once
// 8-bit RGB images: PNG encoding/decoding (libpng), rectangles, blits and text labels drawn with
// a built-in 5x7 bitmap font (no font files, no GL).
#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace cmg {

using Rgb = std::array<std::uint8_t, 3>;

/// Row-major, top row first, 3 bytes a pixel.
struct RgbImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> pixels;

  RgbImage() = default;
  RgbImage(int w, int h, Rgb fill = {0, 0, 0});
  std::uint8_t* at(int x, int y) { return &pixels[(static_cast<std::size_t>(y) * width + x) * 3]; }
  const std::uint8_t* at(int x, int y) const {
    return &pixels[(static_cast<std::size_t>(y) * width + x) * 3];
  }
};

/// PNG bytes of `image`; `level` is the zlib level 0-9 (1 is fast and nearly as small).
std::string encode_png(const RgbImage& image, int level = 1);
/// Encodes and writes atomically (temp file + rename). Throws InputError.
void write_png(const RgbImage& image, const std::filesystem::path& file, int level = 1);
/// Reads any PNG as RGB. Throws InputError naming the file.
RgbImage read_png(const std::filesystem::path& file);

/// Copies `src` into `dst` with its top-left corner at (x, y), clipped.
void blit(const RgbImage& src, RgbImage& dst, int x, int y);
/// Blends `colour` over the rectangle with opacity `alpha` in [0, 1], clipped.
void fill_rect(RgbImage& image, int x, int y, int w, int h, Rgb colour, double alpha = 1.0);

/// Text in the built-in font: digits, letters (shown upper case) and " .,:;-+=%/()#_'!?<>";
/// other characters show as '?'. Each glyph is 5x7 cells of `scale` pixels, advance 6 cells,
/// line height 9 cells. (x, y) is the top-left corner; '\n' starts a new line.
void draw_text(RgbImage& image, int x, int y, std::string_view text, Rgb colour, int scale = 1);
/// Size in pixels that draw_text covers: {width, height}.
std::array<int, 2> text_size(std::string_view text, int scale = 1);
/// The text scale of labels and captions on frames `height` pixels high (1 up to 360 rows).
int label_scale(int height);

}  // namespace cmg
