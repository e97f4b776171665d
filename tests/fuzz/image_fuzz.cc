// libFuzzer target: the PNG and JPEG decoders (dataset files, camera frames on the bus).
#include <cstddef>
#include <cstdint>

#include "common/image/jpeg.h"
#include "common/image/png.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1 || size > (1 << 20)) return 0;
  try {
    if (data[0] & 1) {
      aurora::image::DecodePng(data + 1, size - 1, "fuzz");
    } else {
      aurora::image::DecodeJpeg(data + 1, size - 1, "fuzz");
    }
  } catch (const aurora::image::ImageError&) {
    // the expected outcome for garbage
  }
  return 0;
}
