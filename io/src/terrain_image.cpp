#include "terrain_image.h"

#include <png.h>
#include <tiffio.h>

#include <algorithm>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <memory>

namespace tilam::io_detail {
namespace {

// libpng's simplified API: no setjmp in our code, and the error text comes back in the png_image.
Result<std::string> writePng(png_image& image, const void* buffer, const std::filesystem::path& path) {
  image.version = PNG_IMAGE_VERSION;
  png_alloc_size_t size = 0;
  if (!png_image_write_to_memory(&image, nullptr, &size, 0, buffer, 0, nullptr))
    return Error(path.string() + ": cannot encode the PNG image: " + image.message);
  std::string bytes(size, '\0');
  if (!png_image_write_to_memory(&image, bytes.data(), &size, 0, buffer, 0, nullptr))
    return Error(path.string() + ": cannot encode the PNG image: " + image.message);
  bytes.resize(size);
  return bytes;
}

// A growing byte buffer behind libtiff's client I/O.
struct TiffMemory {
  std::string bytes;
  toff_t position = 0;
  std::string error;
};

tmsize_t tiffRead(thandle_t h, void* data, tmsize_t n) {
  auto* m = static_cast<TiffMemory*>(h);
  const toff_t available = m->position < m->bytes.size() ? m->bytes.size() - m->position : 0;
  const auto count = static_cast<toff_t>(std::min<toff_t>(available, static_cast<toff_t>(n)));
  std::memcpy(data, m->bytes.data() + m->position, count);
  m->position += count;
  return static_cast<tmsize_t>(count);
}

tmsize_t tiffWrite(thandle_t h, void* data, tmsize_t n) {
  auto* m = static_cast<TiffMemory*>(h);
  const auto count = static_cast<toff_t>(n);
  if (m->bytes.size() < m->position + count) m->bytes.resize(m->position + count);
  std::memcpy(m->bytes.data() + m->position, data, count);
  m->position += count;
  return n;
}

toff_t tiffSeek(thandle_t h, toff_t offset, int whence) {
  auto* m = static_cast<TiffMemory*>(h);
  const toff_t base = whence == SEEK_CUR ? m->position : whence == SEEK_END ? m->bytes.size() : 0;
  m->position = base + offset;
  return m->position;
}

int tiffClose(thandle_t) { return 0; }
toff_t tiffSize(thandle_t h) { return static_cast<TiffMemory*>(h)->bytes.size(); }
int tiffMap(thandle_t, void**, toff_t*) { return 0; }
void tiffUnmap(thandle_t, void*, toff_t) {}

// Keeps libtiff's messages in the handle instead of letting its default handler print them.
int tiffMessage(TIFF*, void* user, const char* module, const char* format, va_list args) {
  auto* m = static_cast<TiffMemory*>(user);
  char text[512];
  std::vsnprintf(text, sizeof text, format, args);
  if (m->error.empty()) m->error = std::string(module != nullptr ? module : "libtiff") + ": " + text;
  return 1;  // handled: the global handler stays silent
}

int tiffWarning(TIFF*, void*, const char*, const char*, va_list) { return 1; }

}  // namespace

Result<std::string> encodePng(const Raster<std::uint16_t>& image, const std::filesystem::path& path) {
  png_image png;
  std::memset(&png, 0, sizeof png);
  png.width = static_cast<png_uint_32>(image.width);
  png.height = static_cast<png_uint_32>(image.height);
  png.format = PNG_FORMAT_LINEAR_Y;  // 16-bit samples, stored as given
  png.flags = PNG_IMAGE_FLAG_COLORSPACE_NOT_sRGB;
  return writePng(png, image.pixels.data(), path);
}

Result<std::string> encodePng(const Raster<Rgb8>& image, const std::filesystem::path& path) {
  png_image png;
  std::memset(&png, 0, sizeof png);
  png.width = static_cast<png_uint_32>(image.width);
  png.height = static_cast<png_uint_32>(image.height);
  png.format = PNG_FORMAT_RGB;
  return writePng(png, image.pixels.data(), path);
}

Result<std::string> encodeFloatTiff(const Raster<float>& image, const std::filesystem::path& path) {
  TiffMemory memory;
  std::unique_ptr<TIFFOpenOptions, void (*)(TIFFOpenOptions*)> options(TIFFOpenOptionsAlloc(), TIFFOpenOptionsFree);
  TIFFOpenOptionsSetErrorHandlerExtR(options.get(), tiffMessage, &memory);
  TIFFOpenOptionsSetWarningHandlerExtR(options.get(), tiffWarning, &memory);
  TIFF* tiff = TIFFClientOpenExt(path.string().c_str(), "w", &memory, tiffRead, tiffWrite, tiffSeek, tiffClose,
                                 tiffSize, tiffMap, tiffUnmap, options.get());
  if (tiff == nullptr) return Error(path.string() + ": cannot encode the TIFF image: " + memory.error);
  bool ok = TIFFSetField(tiff, TIFFTAG_IMAGEWIDTH, static_cast<std::uint32_t>(image.width)) &&
            TIFFSetField(tiff, TIFFTAG_IMAGELENGTH, static_cast<std::uint32_t>(image.height)) &&
            TIFFSetField(tiff, TIFFTAG_SAMPLESPERPIXEL, 1) && TIFFSetField(tiff, TIFFTAG_BITSPERSAMPLE, 32) &&
            TIFFSetField(tiff, TIFFTAG_SAMPLEFORMAT, SAMPLEFORMAT_IEEEFP) &&
            TIFFSetField(tiff, TIFFTAG_PHOTOMETRIC, PHOTOMETRIC_MINISBLACK) &&
            TIFFSetField(tiff, TIFFTAG_PLANARCONFIG, PLANARCONFIG_CONTIG) &&
            TIFFSetField(tiff, TIFFTAG_COMPRESSION, COMPRESSION_NONE) && TIFFSetField(tiff, TIFFTAG_ROWSPERSTRIP, 1);
  std::vector<float> row(static_cast<std::size_t>(image.width));
  for (int r = 0; ok && r < image.height; ++r) {
    std::copy_n(image.pixels.begin() + static_cast<std::ptrdiff_t>(r) * image.width, image.width, row.begin());
    ok = TIFFWriteScanline(tiff, row.data(), static_cast<std::uint32_t>(r), 0) == 1;
  }
  ok = ok && TIFFFlush(tiff) == 1;
  TIFFClose(tiff);
  if (!ok || !memory.error.empty())
    return Error(path.string() + ": cannot encode the TIFF image" + (memory.error.empty() ? "" : ": " + memory.error));
  return std::move(memory.bytes);
}

}  // namespace tilam::io_detail
