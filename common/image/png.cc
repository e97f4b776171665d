#include "common/image/png.h"

#include <png.h>
#include <zlib.h>

#include <csetjmp>
#include <cstring>
#include <fstream>
#include <iterator>

namespace aurora::image {
namespace {

// --- PNG in memory (libpng with its own read/write callbacks) ---

struct PngWriteBuffer {
  std::vector<uint8_t> bytes;
};

void PngWrite(png_structp png, png_bytep data, png_size_t length) {
  auto* out = static_cast<PngWriteBuffer*>(png_get_io_ptr(png));
  out->bytes.insert(out->bytes.end(), data, data + length);
}
void PngFlush(png_structp) {}

struct PngReadBuffer {
  const uint8_t* data;
  size_t size;
  size_t pos;
};

void PngRead(png_structp png, png_bytep out, png_size_t length) {
  auto* in = static_cast<PngReadBuffer*>(png_get_io_ptr(png));
  if (in->pos + length > in->size) png_error(png, "truncated PNG data");
  std::memcpy(out, in->data + in->pos, length);
  in->pos += length;
}

[[noreturn]] void PngError(png_structp png, png_const_charp message) {
  auto* what = static_cast<std::string*>(png_get_error_ptr(png));
  *what = message;
  longjmp(png_jmpbuf(png), 1);
}
void PngWarning(png_structp, png_const_charp) {}

}  // namespace

std::vector<uint8_t> EncodePng(const void* pixels, int width, int height, int channels,
                               int bit_depth, int level, bool huffman_only) {
  std::string error;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &error, PngError, PngWarning);
  png_infop info = png_create_info_struct(png);
  PngWriteBuffer out;
  const int bytes_per_sample = bit_depth / 8;
  const size_t row_bytes = static_cast<size_t>(width) * channels * bytes_per_sample;
  std::vector<uint8_t> row(row_bytes);
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    throw ImageError("PNG encoding failed: " + error);
  }
  png_set_write_fn(png, &out, PngWrite, PngFlush);
  png_set_IHDR(png, info, width, height, bit_depth,
               channels == 1 ? PNG_COLOR_TYPE_GRAY : PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_set_compression_level(png, level);
  if (level <= 1 && huffman_only) {
    // The fast setting for depth (camera frames at >= 100 Hz): Huffman coding of unfiltered
    // rows. For noisy 16-bit depth it is ~1.6x faster than filtered LZ77 at the same size
    // (measured: 3.7 ms / 238 KB against 6.0 ms / 239 KB for 640x576).
    png_set_compression_strategy(png, Z_HUFFMAN_ONLY);
    png_set_filter(png, 0, PNG_FILTER_NONE);
  } else if (level <= 1) {
    png_set_filter(png, 0, PNG_FILTER_SUB);
  } else {
    png_set_filter(png, 0, PNG_ALL_FILTERS);
  }
  png_write_info(png, info);
  const auto* src = static_cast<const uint8_t*>(pixels);
  for (int y = 0; y < height; ++y) {
    const uint8_t* s = src + y * row_bytes;
    if (bit_depth == 16) {  // PNG is big-endian
      for (size_t i = 0; i + 1 < row_bytes; i += 2) {
        row[i] = s[i + 1];
        row[i + 1] = s[i];
      }
      png_write_row(png, row.data());
    } else {
      png_write_row(png, const_cast<uint8_t*>(s));
    }
  }
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return std::move(out.bytes);
}

DecodedPng DecodePng(const uint8_t* data, size_t size, const std::string& what) {
  if (size < 8 || png_sig_cmp(data, 0, 8) != 0) throw ImageError(what + ": not a PNG");
  std::string error;
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &error, PngError, PngWarning);
  png_infop info = png_create_info_struct(png);
  PngReadBuffer in{data, size, 0};
  DecodedPng out;
  std::vector<png_bytep> rows;
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    throw ImageError(what + ": corrupt PNG (" + error + ")");
  }
  png_set_read_fn(png, &in, PngRead);
  png_read_info(png, info);
  const int color = png_get_color_type(png, info);
  if (color == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
  if (color & PNG_COLOR_MASK_ALPHA) png_set_strip_alpha(png);
  if (color == PNG_COLOR_TYPE_GRAY && png_get_bit_depth(png, info) < 8) {
    png_set_expand_gray_1_2_4_to_8(png);
  }
  if (png_get_bit_depth(png, info) == 16) png_set_swap(png);  // to host (little-endian)
  png_read_update_info(png, info);
  out.width = static_cast<int>(png_get_image_width(png, info));
  out.height = static_cast<int>(png_get_image_height(png, info));
  out.bit_depth = png_get_bit_depth(png, info);
  out.channels = png_get_channels(png, info);
  const size_t row_bytes = png_get_rowbytes(png, info);
  out.pixels.resize(row_bytes * out.height);
  rows.resize(out.height);
  for (int y = 0; y < out.height; ++y) rows[y] = out.pixels.data() + y * row_bytes;
  png_read_image(png, rows.data());
  png_read_end(png, nullptr);
  png_destroy_read_struct(&png, &info, nullptr);
  return out;
}

std::vector<uint8_t> ReadFileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ImageError(path + ": cannot read image file (missing or unreadable)");
  return std::vector<uint8_t>((std::istreambuf_iterator<char>(in)),
                              std::istreambuf_iterator<char>());
}

void WriteFileBytes(const std::string& path, const std::vector<uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
  if (!out) throw ImageError(path + ": cannot write image file");
}

void WritePngRgb(const std::string& path, const Rgb8& img) {
  WriteFileBytes(path, EncodePng(img.data.data(), img.width, img.height, 3, 8, 6));
}
void WritePngDepth(const std::string& path, const Depth16& img) {
  WriteFileBytes(path, EncodePng(img.data.data(), img.width, img.height, 1, 16, 6));
}
void WritePngMask(const std::string& path, const Mask8& img) {
  WriteFileBytes(path, EncodePng(img.data.data(), img.width, img.height, 1, 8, 6));
}

namespace {

// The PNG file at `path`, decoded; `out` sized to the image it holds, `channels` values a
// pixel, not yet filled.
template <class Image>
DecodedPng ReadPngFile(const std::string& path, int channels, Image* out) {
  const std::vector<uint8_t> bytes = ReadFileBytes(path);
  DecodedPng png = DecodePng(bytes.data(), bytes.size(), path);
  out->width = png.width;
  out->height = png.height;
  out->data.resize(static_cast<size_t>(png.width) * png.height * channels);
  return png;
}

}  // namespace

Rgb8 ReadPngRgb(const std::string& path) {
  Rgb8 out;
  const DecodedPng png = ReadPngFile(path, 3, &out);
  if (png.bit_depth != 8) throw ImageError(path + ": a colour PNG must be 8-bit");
  for (size_t i = 0; i < static_cast<size_t>(png.width) * png.height; ++i) {
    for (int c = 0; c < 3; ++c) {
      out.data[3 * i + c] = png.pixels[png.channels == 1 ? i : 3 * i + c];
    }
  }
  return out;
}

Depth16 ReadPngDepth(const std::string& path) {
  Depth16 out;
  const DecodedPng png = ReadPngFile(path, 1, &out);
  if (png.bit_depth != 16 || png.channels != 1) {
    throw ImageError(
        path + ": a depth PNG must be 16-bit single-channel (millimetres), this one is " +
        std::to_string(png.channels) + " channel(s) at " + std::to_string(png.bit_depth) + " bit");
  }
  std::memcpy(out.data.data(), png.pixels.data(), png.pixels.size());
  return out;
}

Mask8 ReadPngMask(const std::string& path) {
  Mask8 out;
  const DecodedPng png = ReadPngFile(path, 1, &out);
  if (png.bit_depth != 8) throw ImageError(path + ": a mask PNG must be 8-bit");
  for (size_t i = 0; i < out.data.size(); ++i) {
    bool on = false;
    for (int c = 0; c < png.channels; ++c) on = on || png.pixels[png.channels * i + c] != 0;
    out.data[i] = on ? 255 : 0;
  }
  return out;
}

}  // namespace aurora::image
