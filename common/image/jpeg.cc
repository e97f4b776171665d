#include "common/image/jpeg.h"

#include <turbojpeg.h>

#include "common/image/png.h"

namespace aurora::image {

std::vector<uint8_t> EncodeJpeg(const Rgb8& img, int quality) {
  tjhandle tj = tjInitCompress();
  unsigned char* jpeg = nullptr;
  unsigned long jpeg_size = 0;
  const int rc = tjCompress2(tj, img.data.data(), img.width, 0, img.height, TJPF_RGB, &jpeg,
                             &jpeg_size, TJSAMP_420, quality, TJFLAG_FASTDCT);
  std::vector<uint8_t> out;
  if (rc == 0) out.assign(jpeg, jpeg + jpeg_size);
  const std::string error = rc == 0 ? "" : tjGetErrorStr2(tj);
  tjFree(jpeg);
  tjDestroy(tj);
  if (rc != 0) throw ImageError("JPEG encoding failed: " + error);
  return out;
}

Rgb8 DecodeJpeg(const uint8_t* data, size_t size, const std::string& what, int expected_width,
                int expected_height, bool fast_dct) {
  tjhandle tj = tjInitDecompress();
  int w = 0, h = 0, sub = 0, cs = 0;
  if (tjDecompressHeader3(tj, data, size, &w, &h, &sub, &cs) != 0) {
    tjDestroy(tj);
    throw ImageError(what + ": not a readable JPEG");
  }
  if ((expected_width > 0 && w != expected_width) ||
      (expected_height > 0 && h != expected_height)) {
    tjDestroy(tj);
    throw ImageError(what + ": JPEG is " + std::to_string(w) + "x" + std::to_string(h) +
                     ", expected " + std::to_string(expected_width) + "x" +
                     std::to_string(expected_height));
  }
  Rgb8 out;
  out.width = w;
  out.height = h;
  out.data.resize(static_cast<size_t>(w) * h * 3);
  const int rc = tjDecompress2(tj, data, size, out.data.data(), w, 0, h, TJPF_RGB,
                               fast_dct ? TJFLAG_FASTDCT : 0);
  tjDestroy(tj);
  if (rc != 0) throw ImageError(what + ": corrupt JPEG");
  return out;
}

// Files (datasets) are decoded with the accurate DCT; camera frames on the bus with the fast one.
Rgb8 ReadJpegRgb(const std::string& path) {
  const std::vector<uint8_t> bytes = ReadFileBytes(path);
  return DecodeJpeg(bytes.data(), bytes.size(), path, 0, 0, /*fast_dct=*/false);
}

}  // namespace aurora::image
