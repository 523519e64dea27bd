// viewer_png_stats FILE.png [X0 Y0 X1 Y1 [RRGGBB ...]]
// Loads a PNG with Cairo and counts, inside the optional pixel rectangle (default: the whole
// picture), the pixels that are not the white background, those close to the viridis colormap
// of the energy coloring, and those close to each given color (hex, e.g. 0073B2) with the rows
// they span. Prints one JSON object: {"width", "height", "pixels", "non_background", "viridis",
// "colors": {"RRGGBB": [count, first row, last row]}} (rows -1 without a match). The
// GUI tests use it to tell a screenshot that shows the mesh from a blank frame, and to find the
// legend's swatches.

#include "softmanip/render/colormap.hpp"

#include <cairo.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  if (argc != 2 && argc < 6) {
    std::fprintf(stderr, "usage: %s FILE.png [X0 Y0 X1 Y1 [RRGGBB ...]]\n", argv[0]);
    return 2;
  }
  struct Probe {
    std::string hex;
    int r = 0, g = 0, b = 0;
    long count = 0;
    int first = -1, last = -1;
  };
  std::vector<Probe> probes;
  for (int k = 6; k < argc; ++k) {
    const std::string hex = argv[k];
    char* end = nullptr;
    const long v = std::strtol(hex.c_str(), &end, 16);
    if (hex.size() != 6 || *end != '\0') {
      std::fprintf(stderr, "%s: '%s' is not a color RRGGBB\n", argv[0], argv[k]);
      return 2;
    }
    probes.push_back({hex, static_cast<int>((v >> 16) & 0xFF), static_cast<int>((v >> 8) & 0xFF), static_cast<int>(v & 0xFF)});
  }
  cairo_surface_t* s = cairo_image_surface_create_from_png(argv[1]);
  if (cairo_surface_status(s) != CAIRO_STATUS_SUCCESS) {
    std::fprintf(stderr, "%s: cannot read '%s': %s\n", argv[0], argv[1],
                 cairo_status_to_string(cairo_surface_status(s)));
    return 1;
  }
  cairo_surface_flush(s);
  const int w = cairo_image_surface_get_width(s), h = cairo_image_surface_get_height(s);
  const int stride = cairo_image_surface_get_stride(s);
  const unsigned char* data = cairo_image_surface_get_data(s);
  int x0 = 0, y0 = 0, x1 = w, y1 = h;
  if (argc >= 6) {
    x0 = std::clamp(std::atoi(argv[2]), 0, w);
    y0 = std::clamp(std::atoi(argv[3]), 0, h);
    x1 = std::clamp(std::atoi(argv[4]), 0, w);
    y1 = std::clamp(std::atoi(argv[5]), 0, h);
  }
  long pixels = 0, non_background = 0, viridis = 0;
  for (int y = y0; y < y1; ++y) {
    const auto* row = reinterpret_cast<const std::uint32_t*>(data + static_cast<long>(y) * stride);
    for (int x = x0; x < x1; ++x) {
      const std::uint32_t p = row[x]; // ARGB32 / RGB24: 0xAARRGGBB (opaque screenshots)
      const int r = (p >> 16) & 0xFF, g = (p >> 8) & 0xFF, b = p & 0xFF;
      ++pixels;
      if (r < 245 || g < 245 || b < 245) ++non_background;
      for (Probe& q : probes) {
        const int dr = r - q.r, dg = g - q.g, db = b - q.b;
        if (dr * dr + dg * dg + db * db >= 20 * 20) continue;
        ++q.count;
        if (q.first < 0) q.first = y;
        q.last = y;
      }
      for (const auto& c : softmanip::render_detail::kViridis) {
        const double dr = r - 255.0 * c.r, dg = g - 255.0 * c.g, db = b - 255.0 * c.b;
        if (dr * dr + dg * dg + db * db < 30.0 * 30.0) {
          ++viridis;
          break;
        }
      }
    }
  }
  std::printf("{\"width\": %d, \"height\": %d, \"pixels\": %ld, \"non_background\": %ld, \"viridis\": %ld, \"colors\": {", w,
              h, pixels, non_background, viridis);
  for (size_t k = 0; k < probes.size(); ++k)
    std::printf("%s\"%s\": [%ld, %d, %d]", k ? ", " : "", probes[k].hex.c_str(), probes[k].count, probes[k].first,
                probes[k].last);
  std::printf("}}\n");
  cairo_surface_destroy(s);
  return 0;
}
