// viewer_png_stats FILE.png [X0 Y0 X1 Y1]
// Loads a PNG with Cairo and counts, inside the optional pixel rectangle (default: the whole
// picture), the pixels that are not the white background and those close to the viridis colormap
// of the energy coloring. Prints one JSON object: {"width", "height", "pixels", "non_background",
// "viridis"}. The GUI tests use it to tell a screenshot that shows the mesh from a blank frame.

#include "render/colormap.hpp"

#include <cairo.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>

int main(int argc, char** argv) {
  if (argc != 2 && argc != 6) {
    std::fprintf(stderr, "usage: %s FILE.png [X0 Y0 X1 Y1]\n", argv[0]);
    return 2;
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
  if (argc == 6) {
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
      for (const auto& c : softmanip::render_detail::kViridis) {
        const double dr = r - 255.0 * c.r, dg = g - 255.0 * c.g, db = b - 255.0 * c.b;
        if (dr * dr + dg * dg + db * db < 30.0 * 30.0) {
          ++viridis;
          break;
        }
      }
    }
  }
  std::printf("{\"width\": %d, \"height\": %d, \"pixels\": %ld, \"non_background\": %ld, \"viridis\": %ld}\n", w, h,
              pixels, non_background, viridis);
  cairo_surface_destroy(s);
  return 0;
}
