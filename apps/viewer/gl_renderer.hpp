#pragma once
/// @file gl_renderer.hpp
/// OpenGL 3.3 core drawing of the mesh (triangles colored by energy density, edges) and PNG
/// screenshots of the framebuffer (glReadPixels, written with Cairo). Needs a current GL context
/// (libepoxy resolves the entry points).
///
/// Buffers: node positions (2 floats per node) and Ψ per triangle (1 float, in a texture buffer)
/// are re-uploaded when the state changes; the triangle and edge index buffers only when the mesh
/// does. The fragment shader colors each triangle from Ψ[gl_PrimitiveID] with the viridis table,
/// so a 10k-triangle frame uploads ~80 kB instead of a vertex per triangle corner.

#include "app.hpp"

#include <cstdint>
#include <string>

namespace softmanip::viewer {

class GlRenderer {
public:
  GlRenderer() = default;
  ~GlRenderer();
  GlRenderer(const GlRenderer&) = delete;
  GlRenderer& operator=(const GlRenderer&) = delete;

  /// Compiles the shaders and creates the buffers; returns "" or the error.
  std::string init();
  /// Draws the mesh into the current framebuffer (viewport = the whole framebuffer), uploading
  /// positions and colors first if the state changed since the last call.
  void draw(const App& app, const MeshDrawOptions& options);
  /// Bytes uploaded by the last draw (0 when nothing changed).
  std::size_t last_upload_bytes() const { return last_upload_; }
  /// Whether the last draw drew the edges (see MeshDrawOptions::edge_min_pixels).
  bool edges_drawn() const { return edges_drawn_; }

private:
  void upload(const App& app, const MeshDrawOptions& options);

  unsigned program_ = 0;
  int loc_origin_ = -1, loc_scale_ = -1, loc_fb_size_ = -1, loc_mode_ = -1, loc_color_ = -1, loc_hi_ = -1;
  int loc_viridis_ = -1, loc_psi_ = -1;
  unsigned tri_vao_ = 0, edge_vao_ = 0;
  unsigned node_vbo_ = 0, tri_ebo_ = 0, edge_ebo_ = 0;
  unsigned psi_tbo_ = 0, psi_texture_ = 0;
  int tri_indices_ = 0, edge_indices_ = 0;
  double mean_edge_length_ = 0.0; ///< rest space
  std::size_t node_capacity_ = 0, psi_capacity_ = 0;
  std::uint64_t uploaded_x_ = 0, uploaded_topology_ = 0;
  std::size_t last_upload_ = 0;
  bool edges_drawn_ = false;
};

/// Reads the back buffer of the current framebuffer (width × height pixels) and writes it as a PNG
/// via Cairo. Call after drawing and before swapping. Returns "" or the error.
std::string save_framebuffer_png(int width, int height, const std::string& path);

} // namespace softmanip::viewer
