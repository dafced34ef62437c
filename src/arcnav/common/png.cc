#include "arcnav/common/png.h"

#include <csetjmp>
#include <cstdio>
#include <memory>
#include <string>

#include <png.h>

#include "arcnav/common/check.h"

namespace arcnav {
namespace {

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};
using FilePtr = std::unique_ptr<std::FILE, FileCloser>;

// libpng reports errors by longjmp; everything touched after setjmp is plain data created
// before it, so no destructor is skipped. `sink` is a FILE* (write_fn null) or the io pointer
// of write_fn; `palette` (PNG_COLOR_TYPE_PALETTE only) holds RGB triples.
bool WriteRows(std::FILE* file, png_voidp sink, png_rw_ptr write_fn, int width, int height,
               int bit_depth, int color_type, const std::vector<png_bytep>& rows,
               const std::vector<png_color>& palette = {}) {
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  if (png == nullptr) return false;
  png_infop info = png_create_info_struct(png);
  if (info == nullptr || setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    return false;
  }
  if (write_fn != nullptr) {
    png_set_write_fn(png, sink, write_fn, nullptr);
  } else {
    png_init_io(png, file);
  }
  png_set_IHDR(png, info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height),
               bit_depth, color_type, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  if (color_type == PNG_COLOR_TYPE_PALETTE) {
    png_set_PLTE(png, info, palette.data(), static_cast<int>(palette.size()));
    png_set_compression_level(png, 9);
  }
  png_write_info(png, info);
  if (bit_depth == 16) png_set_swap(png);  // our samples are host (little-endian) order
  png_write_image(png, const_cast<png_bytepp>(rows.data()));
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return true;
}

bool WriteRows(std::FILE* file, int width, int height, int bit_depth, int color_type,
               const std::vector<png_bytep>& rows) {
  return WriteRows(file, nullptr, nullptr, width, height, bit_depth, color_type, rows);
}

void AppendToString(png_structp png, png_bytep data, png_size_t length) {
  static_cast<std::string*>(png_get_io_ptr(png))
      ->append(reinterpret_cast<const char*>(data), length);
}

FilePtr Open(const std::string& path, const char* mode) {
  FilePtr f(std::fopen(path.c_str(), mode));
  ARCNAV_THROW_UNLESS(f != nullptr, "PNG '" << path << "': cannot open");
  return f;
}

}  // namespace

void WritePngGray16(const std::string& path, int width, int height,
                    const std::vector<std::uint16_t>& pixels) {
  ARCNAV_THROW_UNLESS(
      width > 0 && height > 0 && pixels.size() == static_cast<std::size_t>(width) * height,
      "PNG '" << path << "': " << pixels.size() << " samples for " << width << "x" << height);
  FilePtr f = Open(path, "wb");
  std::vector<png_bytep> rows(static_cast<std::size_t>(height));
  for (int v = 0; v < height; ++v) {
    rows[v] = reinterpret_cast<png_bytep>(const_cast<std::uint16_t*>(pixels.data()) +
                                          static_cast<std::size_t>(v) * width);
  }
  ARCNAV_THROW_UNLESS(WriteRows(f.get(), width, height, 16, PNG_COLOR_TYPE_GRAY, rows),
                      "PNG '" << path << "': write failed");
}

void WritePngRgb8(const std::string& path, int width, int height,
                  const std::vector<std::uint8_t>& rgb) {
  ARCNAV_THROW_UNLESS(
      width > 0 && height > 0 && rgb.size() == static_cast<std::size_t>(width) * height * 3,
      "PNG '" << path << "': " << rgb.size() << " bytes for " << width << "x" << height << " RGB");
  FilePtr f = Open(path, "wb");
  std::vector<png_bytep> rows(static_cast<std::size_t>(height));
  for (int v = 0; v < height; ++v) {
    rows[v] = const_cast<png_bytep>(rgb.data()) + static_cast<std::size_t>(v) * width * 3;
  }
  ARCNAV_THROW_UNLESS(WriteRows(f.get(), width, height, 8, PNG_COLOR_TYPE_RGB, rows),
                      "PNG '" << path << "': write failed");
}

std::string EncodePngPalette8(int width, int height, const std::vector<std::uint8_t>& indices,
                              const std::vector<std::array<std::uint8_t, 3>>& palette) {
  ARCNAV_THROW_UNLESS(
      width > 0 && height > 0 && indices.size() == static_cast<std::size_t>(width) * height,
      "EncodePngPalette8: " << indices.size() << " indices for " << width << "x" << height);
  ARCNAV_THROW_UNLESS(!palette.empty() && palette.size() <= 256,
                      "EncodePngPalette8: " << palette.size() << " palette entries (1 to 256)");
  for (std::uint8_t i : indices) {
    ARCNAV_THROW_UNLESS(i < palette.size(), "EncodePngPalette8: index "
                                                << int{i} << " beyond the palette's "
                                                << palette.size() << " entries");
  }
  std::vector<png_color> plte;
  for (const auto& c : palette) plte.push_back({c[0], c[1], c[2]});
  std::vector<png_bytep> rows(static_cast<std::size_t>(height));
  for (int v = 0; v < height; ++v) {
    rows[v] = const_cast<png_bytep>(indices.data()) + static_cast<std::size_t>(v) * width;
  }
  std::string out;
  ARCNAV_THROW_UNLESS(WriteRows(nullptr, &out, AppendToString, width, height, 8,
                                PNG_COLOR_TYPE_PALETTE, rows, plte),
                      "EncodePngPalette8: libpng failed");
  return out;
}

namespace {

// Returns 0 on success, 1 on a libpng error, 2 on an unsupported format.
int ReadRows(std::FILE* file, Gray16Image* image) {
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  if (png == nullptr) return 1;
  png_infop info = png_create_info_struct(png);
  std::vector<png_bytep>* rows = new std::vector<png_bytep>();
  if (info == nullptr || setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    delete rows;
    return 1;
  }
  png_init_io(png, file);
  png_read_info(png, info);
  if (png_get_bit_depth(png, info) != 16 || png_get_color_type(png, info) != PNG_COLOR_TYPE_GRAY) {
    png_destroy_read_struct(&png, &info, nullptr);
    delete rows;
    return 2;
  }
  png_set_swap(png);
  image->width = static_cast<int>(png_get_image_width(png, info));
  image->height = static_cast<int>(png_get_image_height(png, info));
  image->pixels.resize(static_cast<std::size_t>(image->width) * image->height);
  rows->resize(static_cast<std::size_t>(image->height));
  for (int v = 0; v < image->height; ++v) {
    (*rows)[v] = reinterpret_cast<png_bytep>(image->pixels.data() +
                                             static_cast<std::size_t>(v) * image->width);
  }
  png_read_image(png, rows->data());
  png_read_end(png, nullptr);
  png_destroy_read_struct(&png, &info, nullptr);
  delete rows;
  return 0;
}

}  // namespace

Gray16Image ReadPngGray16(const std::string& path) {
  FilePtr f = Open(path, "rb");
  Gray16Image image;
  const int status = ReadRows(f.get(), &image);
  ARCNAV_THROW_UNLESS(status != 1, "PNG '" << path << "': not a readable PNG");
  ARCNAV_THROW_UNLESS(status != 2, "PNG '" << path << "': not 16-bit grayscale");
  return image;
}

}  // namespace arcnav
