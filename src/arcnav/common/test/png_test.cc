#include "arcnav/common/png.h"

#include <cstring>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <png.h>

#include "arcnav/common/check.h"

namespace arcnav {
namespace {

struct Reader {
  const std::string* data;
  std::size_t at = 0;
};

void ReadFromString(png_structp png, png_bytep out, png_size_t length) {
  auto* r = static_cast<Reader*>(png_get_io_ptr(png));
  ASSERT_LE(r->at + length, r->data->size());
  std::memcpy(out, r->data->data() + r->at, length);
  r->at += length;
}

struct Decoded {
  int width = 0, height = 0, colour_type = -1, bit_depth = 0;
  std::vector<std::uint8_t> indices;
  std::vector<png_color> palette;
};

// Decodes with libpng, no transformations: palette indices as stored.
Decoded Decode(const std::string& bytes) {
  Decoded d;
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png_create_info_struct(png);
  Reader reader{&bytes};
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    ADD_FAILURE() << "libpng could not read the image";
    return d;
  }
  png_set_read_fn(png, &reader, ReadFromString);
  png_read_info(png, info);
  d.width = static_cast<int>(png_get_image_width(png, info));
  d.height = static_cast<int>(png_get_image_height(png, info));
  d.colour_type = png_get_color_type(png, info);
  d.bit_depth = png_get_bit_depth(png, info);
  png_colorp plte = nullptr;
  int n = 0;
  png_get_PLTE(png, info, &plte, &n);
  d.palette.assign(plte, plte + n);
  d.indices.resize(static_cast<std::size_t>(d.width) * d.height);
  std::vector<png_bytep> rows(d.height);
  for (int v = 0; v < d.height; ++v) rows[v] = d.indices.data() + v * d.width;
  png_read_image(png, rows.data());
  png_destroy_read_struct(&png, &info, nullptr);
  return d;
}

TEST(EncodePngPalette8Test, DecodesToTheSameIndicesAndPalette) {
  const int w = 37, h = 11;
  std::vector<std::array<std::uint8_t, 3>> palette;
  for (int i = 0; i < 65; ++i) {
    palette.push_back({static_cast<std::uint8_t>(i * 3), static_cast<std::uint8_t>(255 - i),
                       static_cast<std::uint8_t>(i * 7 % 256)});
  }
  std::vector<std::uint8_t> indices(w * h);
  for (int i = 0; i < w * h; ++i) indices[i] = static_cast<std::uint8_t>((i * 13 + i / w) % 65);
  const std::string png = EncodePngPalette8(w, h, indices, palette);
  EXPECT_EQ(png.substr(1, 3), "PNG");
  const Decoded d = Decode(png);
  EXPECT_EQ(d.width, w);
  EXPECT_EQ(d.height, h);
  EXPECT_EQ(d.colour_type, PNG_COLOR_TYPE_PALETTE);
  EXPECT_EQ(d.bit_depth, 8);
  EXPECT_EQ(d.indices, indices);
  ASSERT_EQ(d.palette.size(), palette.size());
  for (std::size_t i = 0; i < palette.size(); ++i) {
    EXPECT_EQ(d.palette[i].red, palette[i][0]);
    EXPECT_EQ(d.palette[i].green, palette[i][1]);
    EXPECT_EQ(d.palette[i].blue, palette[i][2]);
  }
  // Deterministic bytes.
  EXPECT_EQ(EncodePngPalette8(w, h, indices, palette), png);
}

TEST(EncodePngPalette8Test, RejectsBadInput) {
  const std::vector<std::array<std::uint8_t, 3>> two = {{0, 0, 0}, {255, 255, 255}};
  EXPECT_THROW(EncodePngPalette8(2, 2, {0, 1, 0}, two), InputError);
  EXPECT_THROW(EncodePngPalette8(2, 1, {0, 2}, two), InputError);
  EXPECT_THROW(EncodePngPalette8(1, 1, {0}, {}), InputError);
  EXPECT_THROW(EncodePngPalette8(0, 1, {}, two), InputError);
}

}  // namespace
}  // namespace arcnav
