#include "tilam/io/heatmap_image.h"

#include <ft2build.h>
#include FT_FREETYPE_H

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>

#include "terrain_image.h"
#include "tilam/io/atomic_file.h"

namespace tilam {
namespace {

constexpr Rgb8Pixel kWhite{255, 255, 255};
constexpr Rgb8Pixel kInk{25, 25, 25};
constexpr Rgb8Pixel kGrey{200, 200, 200};

// UTF-8 to code points (invalid bytes become '?').
std::vector<char32_t> codePoints(const std::string& text) {
  std::vector<char32_t> out;
  for (std::size_t i = 0; i < text.size();) {
    const auto c = static_cast<unsigned char>(text[i]);
    int extra = c < 0x80 ? 0 : (c >> 5) == 0x6 ? 1 : (c >> 4) == 0xE ? 2 : (c >> 3) == 0x1E ? 3 : -1;
    if (extra < 0 || i + static_cast<std::size_t>(extra) >= text.size() + (extra == 0 ? 1 : 0)) {
      out.push_back(U'?');
      ++i;
      continue;
    }
    char32_t cp = extra == 0 ? c : extra == 1 ? (c & 0x1F) : extra == 2 ? (c & 0x0F) : (c & 0x07);
    for (int k = 1; k <= extra; ++k) cp = (cp << 6) | (static_cast<unsigned char>(text[i + k]) & 0x3F);
    out.push_back(cp);
    i += static_cast<std::size_t>(extra) + 1;
  }
  return out;
}

// A grey coverage buffer.
struct Coverage {
  int width = 0, height = 0;
  std::vector<std::uint8_t> alpha;
};

// One FreeType library and face, owned by one rendering.
class Font {
 public:
  static std::unique_ptr<Font> open(const std::filesystem::path& path, std::string& note) {
    auto font = std::unique_ptr<Font>(new Font);
    if (FT_Init_FreeType(&font->library_) != 0) {
      note = "FreeType could not start";
      return nullptr;
    }
    if (FT_New_Face(font->library_, path.string().c_str(), 0, &font->face_) != 0) {
      note = path.string() + ": FreeType cannot load this font";
      return nullptr;
    }
    note = "font " + path.string();
    return font;
  }
  ~Font() {
    if (face_ != nullptr) FT_Done_Face(face_);
    if (library_ != nullptr) FT_Done_FreeType(library_);
  }
  Font(const Font&) = delete;
  Font& operator=(const Font&) = delete;

  // The text's coverage at `px` pixels, with its baseline at `ascent` rows from the top.
  Coverage render(const std::string& text, int px, int* ascent) {
    FT_Set_Pixel_Sizes(face_, 0, static_cast<FT_UInt>(px));
    const int asc = static_cast<int>(face_->size->metrics.ascender >> 6);
    const int desc = static_cast<int>(-(face_->size->metrics.descender >> 6));
    const std::vector<char32_t> cps = codePoints(text);
    int width = 0;
    for (char32_t cp : cps)
      if (FT_Load_Char(face_, cp, FT_LOAD_DEFAULT) == 0) width += static_cast<int>(face_->glyph->advance.x >> 6);
    Coverage c;
    c.width = std::max(width, 1);
    c.height = asc + desc + 1;
    c.alpha.assign(static_cast<std::size_t>(c.width) * c.height, 0);
    int pen = 0;
    for (char32_t cp : cps) {
      if (FT_Load_Char(face_, cp, FT_LOAD_RENDER) != 0) continue;
      const FT_GlyphSlot g = face_->glyph;
      const FT_Bitmap& b = g->bitmap;
      for (unsigned r = 0; r < b.rows; ++r) {
        for (unsigned col = 0; col < b.width; ++col) {
          const int x = pen + g->bitmap_left + static_cast<int>(col);
          const int y = asc - g->bitmap_top + static_cast<int>(r);
          if (x < 0 || y < 0 || x >= c.width || y >= c.height) continue;
          std::uint8_t& a = c.alpha[static_cast<std::size_t>(y) * c.width + x];
          a = std::max(a, b.buffer[static_cast<std::ptrdiff_t>(r) * b.pitch + col]);
        }
      }
      pen += static_cast<int>(g->advance.x >> 6);
    }
    if (ascent != nullptr) *ascent = asc;
    return c;
  }

 private:
  Font() = default;
  FT_Library library_ = nullptr;
  FT_Face face_ = nullptr;
};

class Canvas {
 public:
  explicit Canvas(HeatmapImage& image) : image_(image) {}
  void set(int row, int col, const Rgb8Pixel& p) {
    if (row < 0 || col < 0 || row >= image_.height || col >= image_.width) return;
    image_.pixels[static_cast<std::size_t>(row) * image_.width + col] = p;
  }
  void blend(int row, int col, const Rgb8Pixel& p, std::uint8_t alpha) {
    if (alpha == 0 || row < 0 || col < 0 || row >= image_.height || col >= image_.width) return;
    Rgb8Pixel& q = image_.pixels[static_cast<std::size_t>(row) * image_.width + col];
    for (int k = 0; k < 3; ++k) q[k] = static_cast<std::uint8_t>((q[k] * (255 - alpha) + p[k] * alpha + 127) / 255);
  }
  void fill(int row0, int col0, int rows, int cols, const Rgb8Pixel& p) {
    for (int r = row0; r < row0 + rows; ++r)
      for (int c = col0; c < col0 + cols; ++c) set(r, c, p);
  }
  void frame(int row0, int col0, int rows, int cols, int thickness, const Rgb8Pixel& p) {
    fill(row0, col0, thickness, cols, p);
    fill(row0 + rows - thickness, col0, thickness, cols, p);
    fill(row0, col0, rows, thickness, p);
    fill(row0, col0 + cols - thickness, rows, thickness, p);
  }

  // Text centred on column `cx` (align 0), left-aligned at cx (align 1) or right-aligned (align -1), with its
  // vertical middle at row `cy`.
  void text(Font* font, const std::string& s, int px, int cx, int cy, const Rgb8Pixel& colour, int align = 0) {
    if (font == nullptr || s.empty()) return;
    int ascent = 0;
    const Coverage c = font->render(s, px, &ascent);
    const int x0 = align == 0 ? cx - c.width / 2 : align > 0 ? cx : cx - c.width;
    const int y0 = cy - c.height / 2;
    for (int y = 0; y < c.height; ++y)
      for (int x = 0; x < c.width; ++x)
        blend(y0 + y, x0 + x, colour, c.alpha[static_cast<std::size_t>(y) * c.width + x]);
  }
  // Text reading bottom to top, centred at (cx, cy).
  void verticalText(Font* font, const std::string& s, int px, int cx, int cy, const Rgb8Pixel& colour) {
    if (font == nullptr || s.empty()) return;
    const Coverage c = font->render(s, px, nullptr);
    // Horizontal (x, y) goes to column cx - h/2 + y, row cy + w/2 - x.
    for (int y = 0; y < c.height; ++y)
      for (int x = 0; x < c.width; ++x)
        blend(cy + c.width / 2 - x, cx - c.height / 2 + y, colour, c.alpha[static_cast<std::size_t>(y) * c.width + x]);
  }
  int textWidth(Font* font, const std::string& s, int px) {
    return font == nullptr || s.empty() ? 0 : font->render(s, px, nullptr).width;
  }

 private:
  HeatmapImage& image_;
};

Rgb8Pixel mix(const Rgb8Pixel& a, const Rgb8Pixel& b, double t) {
  Rgb8Pixel p;
  for (int k = 0; k < 3; ++k) p[k] = static_cast<std::uint8_t>(std::lround(a[k] + (b[k] - a[k]) * t));
  return p;
}

double luminance(const Rgb8Pixel& p) { return 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2]; }

// The colour bar's ticks within [1/limit, limit], at least `min_gap` apart on a bar of `height` pixels (log scale):
// 1, then outward from it.
std::vector<double> ticks(double limit, int height, int min_gap) {
  static constexpr double kCandidates[] = {0.1, 0.2, 1.0 / 3, 0.5, 2.0 / 3, 0.8, 1.25, 1.5, 2.0, 3.0, 5.0, 10.0};
  const auto y = [&](double t) { return (std::log(t) / std::log(limit) + 1.0) / 2.0 * height; };
  std::vector<double> out = {1.0};
  double last_up = y(1.0), last_down = y(1.0);
  for (double t : kCandidates) {  // above 1, ascending
    if (t <= 1.0 || t > limit + 1e-9) continue;
    if (y(t) - last_up >= min_gap) out.push_back(t), last_up = y(t);
  }
  for (auto it = std::rbegin(kCandidates); it != std::rend(kCandidates); ++it) {  // below 1, descending
    const double t = *it;
    if (t >= 1.0 || t < 1.0 / limit - 1e-9) continue;
    if (last_down - y(t) >= min_gap) out.push_back(t), last_down = y(t);
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::string tickLabel(double t) {
  char buf[32];
  if (t >= 1.0 || std::abs(t * 100 - std::round(t * 100)) < 1e-6)
    std::snprintf(buf, sizeof buf, "%g", std::round(t * 100) / 100);
  else
    std::snprintf(buf, sizeof buf, "%.2f", t);
  return buf;
}

}  // namespace

Rgb8Pixel divergingColour(double ratio, double limit_ratio) {
  if (!std::isfinite(ratio) || ratio <= 0.0 || !(limit_ratio > 1.0)) return {128, 128, 128};
  const double t = std::clamp(std::log(ratio) / std::log(limit_ratio), -1.0, 1.0);
  // ColorBrewer RdBu (reversed: blue for small ratios), white in the middle.
  static constexpr Rgb8Pixel kBlue[] = {
      {255, 255, 255}, {209, 229, 240}, {146, 197, 222}, {67, 147, 195}, {33, 102, 172}};
  static constexpr Rgb8Pixel kRed[] = {{255, 255, 255}, {253, 219, 199}, {244, 165, 130}, {214, 96, 77}, {178, 24, 43}};
  const Rgb8Pixel* ramp = t < 0 ? kBlue : kRed;
  const double u = std::abs(t) * 4.0;
  const int i = std::min(static_cast<int>(u), 3);
  return mix(ramp[i], ramp[i + 1], u - i);
}

std::optional<std::filesystem::path> findHeatmapFont(const std::string& requested) {
  std::error_code ec;
  if (!requested.empty()) {
    if (std::filesystem::is_regular_file(requested, ec)) return std::filesystem::path(requested);
    return std::nullopt;
  }
  static constexpr const char* kPlaces[] = {
      "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",  // Debian, Ubuntu (fonts-dejavu-core)
      "/usr/share/fonts/dejavu/DejaVuSans.ttf",           // Fedora
      "/usr/share/fonts/TTF/DejaVuSans.ttf",              // Arch
      "/usr/share/fonts/dejavu-sans-fonts/DejaVuSans.ttf",
      "/usr/local/share/fonts/DejaVuSans.ttf",
  };
  for (const char* p : kPlaces)
    if (std::filesystem::is_regular_file(p, ec)) return std::filesystem::path(p);
  return std::nullopt;
}

Result<HeatmapImage> renderHeatmap(const HeatmapSpec& spec) {
  const int rows = static_cast<int>(spec.row_labels.size());
  const int cols = static_cast<int>(spec.column_labels.size());
  if (rows == 0 || cols == 0) return Error("heat map: no rows or no columns");
  if (spec.cells.size() != spec.row_labels.size()) return Error("heat map: cells and row labels differ in number");
  for (const auto& row : spec.cells)
    if (row.size() != spec.column_labels.size()) return Error("heat map: a row's cells and the columns differ");

  const int cw = heatmapCellWidth(cols), ch = heatmapCellHeight(rows);
  HeatmapImage image;
  image.width = heatmapWidth(cols);
  image.height = heatmapHeight(rows);
  image.pixels.assign(static_cast<std::size_t>(image.width) * image.height, kWhite);

  // The colour map's saturation: from the data unless given.
  double limit = spec.limit_ratio;
  if (!(limit > 1.0)) {
    double largest = 1.25;
    for (const auto& row : spec.cells)
      for (const HeatmapCell& c : row)
        if (c.ratio && std::isfinite(*c.ratio) && *c.ratio > 0)
          largest = std::max(largest, std::exp(std::abs(std::log(*c.ratio))));
    limit = 10.0;
    for (double candidate : {1.25, 1.5, 2.0, 3.0, 5.0, 10.0})
      if (candidate >= largest - 1e-9) {
        limit = candidate;
        break;
      }
  }
  image.limit_ratio = limit;

  std::unique_ptr<Font> font;
  if (std::optional<std::filesystem::path> path = findHeatmapFont(spec.font_path)) {
    font = Font::open(*path, image.font_note);
  } else {
    image.font_note = spec.font_path.empty() ? "no font found (DejaVu Sans: apt-get install fonts-dejavu-core)"
                                             : spec.font_path + ": no such font file";
  }
  image.text_drawn = font != nullptr;
  Font* f = font.get();
  Canvas canvas(image);

  // Title and subtitle; the title shrinks to fit.
  int title_px = 18;
  while (title_px > 11 && canvas.textWidth(f, spec.title, title_px) > image.width - 20) --title_px;
  canvas.text(f, spec.title, title_px, image.width / 2, 24, kInk);
  int sub_px = 13;
  while (sub_px > 9 && canvas.textWidth(f, spec.subtitle, sub_px) > image.width - 20) --sub_px;
  canvas.text(f, spec.subtitle, sub_px, image.width / 2, 50, {80, 80, 80});

  // Cells.
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const HeatmapCell& cell = spec.cells[static_cast<std::size_t>(r)][static_cast<std::size_t>(c)];
      const int y0 = kHeatmapTop + r * ch;
      const int x0 = kHeatmapLeft + c * cw;
      const Rgb8Pixel bg = cell.ratio ? divergingColour(*cell.ratio, limit) : kGrey;
      canvas.fill(y0, x0, ch, cw, bg);
      if (!cell.ratio) {
        for (int y = 0; y < ch; ++y)
          for (int x = 0; x < cw; ++x)
            if ((x + y) % 12 == 0) canvas.set(y0 + y, x0 + x, {150, 150, 150});
      }
      canvas.frame(y0, x0, ch, cw, 1, {255, 255, 255});
      if (cell.outlined) canvas.frame(y0 + 2, x0 + 2, ch - 4, cw - 4, 3, kInk);
      const Rgb8Pixel ink = luminance(bg) < 120 ? kWhite : kInk;
      const int mid = y0 + ch / 2;
      canvas.text(f, cell.text, 22, x0 + cw / 2, cell.subtext.empty() ? mid : mid - 12, ink);
      canvas.text(f, cell.subtext, 14, x0 + cw / 2, mid + 16, ink);
    }
  }
  const int grid_right = kHeatmapLeft + cols * cw;
  const int grid_bottom = kHeatmapTop + rows * ch;
  canvas.frame(kHeatmapTop - 1, kHeatmapLeft - 1, rows * ch + 2, cols * cw + 2, 1, {90, 90, 90});

  // Axis labels.
  for (int c = 0; c < cols; ++c)
    canvas.text(f, spec.column_labels[static_cast<std::size_t>(c)], 15, kHeatmapLeft + c * cw + cw / 2,
                grid_bottom + 16, kInk);
  canvas.text(f, spec.x_label, 15, kHeatmapLeft + cols * cw / 2, grid_bottom + 48, kInk);
  for (int r = 0; r < rows; ++r)
    canvas.text(f, spec.row_labels[static_cast<std::size_t>(r)], 15, kHeatmapLeft - 10, kHeatmapTop + r * ch + ch / 2,
                kInk, -1);
  canvas.verticalText(f, spec.y_label, 15, 28, kHeatmapTop + rows * ch / 2, kInk);

  // Colour bar: log scale, 1/limit at the bottom, limit on top.
  const int bar_x = grid_right + 28, bar_w = 22;
  const int bar_top = kHeatmapTop, bar_h = rows * ch;
  const double log_limit = std::log(limit);
  for (int y = 0; y < bar_h; ++y) {
    const double u = 1.0 - (y + 0.5) / bar_h;  // 0 bottom .. 1 top
    const Rgb8Pixel p = divergingColour(std::exp((2.0 * u - 1.0) * log_limit), limit);
    canvas.fill(bar_top + y, bar_x, 1, bar_w, p);
  }
  canvas.frame(bar_top, bar_x, bar_h, bar_w, 1, {90, 90, 90});
  for (double t : ticks(limit, bar_h, 18)) {
    const double u = (std::log(t) / log_limit + 1.0) / 2.0;
    const int y = bar_top + static_cast<int>(std::lround((1.0 - u) * (bar_h - 1)));
    canvas.fill(y, bar_x + bar_w, 1, 5, kInk);
    canvas.text(f, tickLabel(t), 12, bar_x + bar_w + 8, y, kInk, 1);
  }
  canvas.verticalText(f, spec.colour_bar_label, 13, image.width - 18, bar_top + bar_h / 2, kInk);
  return image;
}

Status writeHeatmapPng(const std::filesystem::path& path, const HeatmapImage& image) {
  io_detail::Raster<io_detail::Rgb8> raster(image.width, image.height, {255, 255, 255});
  std::copy(image.pixels.begin(), image.pixels.end(), raster.pixels.begin());
  Result<std::string> bytes = io_detail::encodePng(raster, path);
  if (!bytes) return bytes.error();
  return writeFileAtomically(path, *bytes);
}

}  // namespace tilam
