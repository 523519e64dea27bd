// OpenGL 3.3 core mesh drawing and framebuffer screenshots (see gl_renderer.hpp).

#include "gl_renderer.hpp"

#include "softmanip/render/colormap.hpp" // the library's viridis table: the same colors as the Cairo renderer

#include <cairo.h>
#include <epoxy/gl.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <tuple>
#include <type_traits>
#include <set>
#include <utility>
#include <vector>

namespace softmanip::viewer {

namespace {

// Colors as in src/render/render.cpp.
constexpr float kPlainFill[4] = {0.70f, 0.78f, 0.88f, 1.0f};
constexpr float kEdge[4] = {0.45f, 0.45f, 0.45f, 0.8f};

const char* kVertexShader = R"(#version 330 core
layout(location = 0) in vec2 a_position; // world
uniform vec2 u_origin;   // framebuffer position of the world origin
uniform float u_scale;   // framebuffer pixels per world unit
uniform vec2 u_fb_size;  // framebuffer size in pixels
void main() {
  vec2 fb = vec2(u_origin.x + u_scale * a_position.x, u_origin.y - u_scale * a_position.y);
  gl_Position = vec4(2.0 * fb.x / u_fb_size.x - 1.0, 1.0 - 2.0 * fb.y / u_fb_size.y, 0.0, 1.0);
}
)";

// u_mode 0: u_color; 1: viridis(Ψ / u_hi) of this triangle, magenta where Ψ is not finite (inverted).
const char* kFragmentShader = R"(#version 330 core
uniform int u_mode;
uniform vec4 u_color;
uniform float u_hi;
uniform vec3 u_viridis[11];
uniform samplerBuffer u_psi;
out vec4 frag_color;
void main() {
  if (u_mode == 0) {
    frag_color = u_color;
    return;
  }
  float psi = texelFetch(u_psi, gl_PrimitiveID).r;
  if (isinf(psi) || isnan(psi)) {
    frag_color = vec4(1.0, 0.0, 1.0, 1.0);
    return;
  }
  float s = clamp(psi / u_hi, 0.0, 1.0) * 10.0;
  int i = min(int(floor(s)), 9);
  frag_color = vec4(mix(u_viridis[i], u_viridis[i + 1], s - float(i)), 1.0);
}
)";

std::string compile(GLenum type, const char* source, GLuint& shader) {
  shader = glCreateShader(type);
  glShaderSource(shader, 1, &source, nullptr);
  glCompileShader(shader);
  GLint ok = 0;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (ok) return "";
  char log[2048] = {};
  glGetShaderInfoLog(shader, sizeof log, nullptr, log);
  return std::string("shader compilation failed: ") + log;
}

/// Uploads `bytes` into `buffer` (bound to `target`), growing it when needed.
void upload_buffer(GLenum target, GLuint buffer, const void* data, std::size_t bytes, std::size_t& capacity) {
  glBindBuffer(target, buffer);
  if (bytes > capacity) {
    glBufferData(target, static_cast<GLsizeiptr>(bytes), data, GL_DYNAMIC_DRAW);
    capacity = bytes;
  } else {
    glBufferSubData(target, 0, static_cast<GLsizeiptr>(bytes), data);
  }
}

} // namespace

GlRenderer::~GlRenderer() {
  if (program_ == 0) return;
  glDeleteProgram(program_);
  const GLuint buffers[] = {node_vbo_, tri_ebo_, edge_ebo_, psi_tbo_};
  glDeleteBuffers(4, buffers);
  glDeleteTextures(1, &psi_texture_);
  const GLuint arrays[] = {tri_vao_, edge_vao_};
  glDeleteVertexArrays(2, arrays);
}

std::string GlRenderer::init() {
  GLuint vs = 0, fs = 0;
  std::string err = compile(GL_VERTEX_SHADER, kVertexShader, vs);
  if (err.empty()) err = compile(GL_FRAGMENT_SHADER, kFragmentShader, fs);
  if (!err.empty()) return err;
  program_ = glCreateProgram();
  glAttachShader(program_, vs);
  glAttachShader(program_, fs);
  glLinkProgram(program_);
  glDeleteShader(vs);
  glDeleteShader(fs);
  GLint ok = 0;
  glGetProgramiv(program_, GL_LINK_STATUS, &ok);
  if (!ok) {
    char log[2048] = {};
    glGetProgramInfoLog(program_, sizeof log, nullptr, log);
    return std::string("shader link failed: ") + log;
  }
  loc_origin_ = glGetUniformLocation(program_, "u_origin");
  loc_scale_ = glGetUniformLocation(program_, "u_scale");
  loc_fb_size_ = glGetUniformLocation(program_, "u_fb_size");
  loc_mode_ = glGetUniformLocation(program_, "u_mode");
  loc_color_ = glGetUniformLocation(program_, "u_color");
  loc_hi_ = glGetUniformLocation(program_, "u_hi");
  loc_viridis_ = glGetUniformLocation(program_, "u_viridis");
  loc_psi_ = glGetUniformLocation(program_, "u_psi");

  // The library's viridis samples (the Cairo renderer's colormap), interpolated in the shader.
  const auto& table = render_detail::kViridis;
  static_assert(std::tuple_size_v<std::decay_t<decltype(table)>> == 11, "the shader expects 11 samples");
  float viridis[3 * 11];
  for (size_t i = 0; i < table.size(); ++i) {
    viridis[3 * i] = static_cast<float>(table[i].r);
    viridis[3 * i + 1] = static_cast<float>(table[i].g);
    viridis[3 * i + 2] = static_cast<float>(table[i].b);
  }
  glUseProgram(program_);
  glUniform3fv(loc_viridis_, 11, viridis);
  glUniform1i(loc_psi_, 0);
  glUseProgram(0);

  glGenBuffers(1, &node_vbo_);
  glGenBuffers(1, &tri_ebo_);
  glGenBuffers(1, &edge_ebo_);
  glGenBuffers(1, &psi_tbo_);
  glGenTextures(1, &psi_texture_);
  // Two VAOs over the same node positions: triangles and edges.
  glGenVertexArrays(1, &tri_vao_);
  glGenVertexArrays(1, &edge_vao_);
  for (auto [vao, ebo] : {std::pair{tri_vao_, tri_ebo_}, std::pair{edge_vao_, edge_ebo_}}) {
    glBindVertexArray(vao);
    glBindBuffer(GL_ARRAY_BUFFER, node_vbo_);
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, 2 * sizeof(float), nullptr);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, ebo);
  }
  glBindVertexArray(0);
  glBindBuffer(GL_ARRAY_BUFFER, 0);
  return "";
}

void GlRenderer::upload(const App& app, const MeshDrawOptions& /*options*/) {
  last_upload_ = 0;
  const Model& m = app.session.model();
  if (uploaded_topology_ != app.session.topology_version()) {
    std::vector<GLuint> tri;
    tri.reserve(3 * m.triangles.size());
    // Unique edges of the triangle mesh (each interior edge once).
    std::set<std::pair<int, int>> edges;
    for (const auto& t : m.triangles)
      for (int k = 0; k < 3; ++k) {
        tri.push_back(static_cast<GLuint>(t[k]));
        const int a = t[k], b = t[(k + 1) % 3];
        edges.emplace(std::min(a, b), std::max(a, b));
      }
    std::vector<GLuint> idx;
    idx.reserve(2 * edges.size());
    double total = 0.0;
    for (const auto& [a, b] : edges) {
      idx.push_back(static_cast<GLuint>(a));
      idx.push_back(static_cast<GLuint>(b));
      total += (node(m.rest, a) - node(m.rest, b)).norm();
    }
    mean_edge_length_ = edges.empty() ? 0.0 : total / static_cast<double>(edges.size());
    // Element buffers are VAO state: bind through their VAOs.
    glBindVertexArray(tri_vao_);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(tri.size() * sizeof(GLuint)), tri.data(),
                 GL_STATIC_DRAW);
    glBindVertexArray(edge_vao_);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(idx.size() * sizeof(GLuint)), idx.data(),
                 GL_STATIC_DRAW);
    glBindVertexArray(0);
    tri_indices_ = static_cast<int>(tri.size());
    edge_indices_ = static_cast<int>(idx.size());
    uploaded_topology_ = app.session.topology_version();
    uploaded_x_ = 0; // force the rest
    last_upload_ += (tri.size() + idx.size()) * sizeof(GLuint);
  }
  if (uploaded_x_ == app.session.x_version()) return;

  const Eigen::VectorXd& x = app.session.x();
  std::vector<float> nodes(static_cast<size_t>(x.size()));
  for (Eigen::Index k = 0; k < x.size(); ++k) nodes[static_cast<size_t>(k)] = static_cast<float>(x[k]);
  upload_buffer(GL_ARRAY_BUFFER, node_vbo_, nodes.data(), nodes.size() * sizeof(float), node_capacity_);
  glBindBuffer(GL_ARRAY_BUFFER, 0);

  const Eigen::VectorXd& psi = app.session.energy_densities();
  std::vector<float> values(static_cast<size_t>(psi.size()));
  for (Eigen::Index t = 0; t < psi.size(); ++t)
    values[static_cast<size_t>(t)] =
        std::isfinite(psi[t]) ? static_cast<float>(psi[t]) : std::numeric_limits<float>::infinity();
  const std::size_t capacity_before = psi_capacity_;
  upload_buffer(GL_TEXTURE_BUFFER, psi_tbo_, values.data(), values.size() * sizeof(float), psi_capacity_);
  if (psi_capacity_ != capacity_before) { // (re)attach the storage to the texture after it was reallocated
    glBindTexture(GL_TEXTURE_BUFFER, psi_texture_);
    glTexBuffer(GL_TEXTURE_BUFFER, GL_R32F, psi_tbo_);
    glBindTexture(GL_TEXTURE_BUFFER, 0);
  }
  glBindBuffer(GL_TEXTURE_BUFFER, 0);
  uploaded_x_ = app.session.x_version();
  last_upload_ += (nodes.size() + values.size()) * sizeof(float);
}

void GlRenderer::draw(const App& app, const MeshDrawOptions& options) {
  if (program_ == 0) return;
  upload(app, options);
  const Geometry& g = app.view.geometry();
  const ViewTransform& v = app.view.transform();
  glUseProgram(program_);
  glUniform2f(loc_origin_, static_cast<float>(v.origin.x()), static_cast<float>(v.origin.y()));
  glUniform1f(loc_scale_, static_cast<float>(v.scale));
  glUniform2f(loc_fb_size_, static_cast<float>(g.framebuffer_size.x()), static_cast<float>(g.framebuffer_size.y()));
  glDisable(GL_DEPTH_TEST);
  glDisable(GL_CULL_FACE);
  glDisable(GL_SCISSOR_TEST);
  glEnable(GL_BLEND);
  glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);

  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_BUFFER, psi_texture_);
  if (options.color_by_energy) {
    glUniform1i(loc_mode_, 1);
    glUniform1f(loc_hi_, static_cast<float>(app.session.energy_range_hi()));
  } else {
    glUniform1i(loc_mode_, 0);
    glUniform4fv(loc_color_, 1, kPlainFill);
  }
  glBindVertexArray(tri_vao_);
  glDrawElements(GL_TRIANGLES, tri_indices_, GL_UNSIGNED_INT, nullptr);
  edges_drawn_ = options.edges && edge_indices_ > 0 &&
                 mean_edge_length_ * v.scale >= options.edge_min_pixels * g.pixel_scale();
  if (edges_drawn_) {
    glUniform1i(loc_mode_, 0);
    glUniform4fv(loc_color_, 1, kEdge);
    glBindVertexArray(edge_vao_);
    glDrawElements(GL_LINES, edge_indices_, GL_UNSIGNED_INT, nullptr);
  }
  glBindVertexArray(0);
  glBindTexture(GL_TEXTURE_BUFFER, 0);
  glUseProgram(0);
}

std::string save_framebuffer_png(int width, int height, const std::string& path) {
  if (width <= 0 || height <= 0) return "empty framebuffer";
  if (path.empty()) return "no file name given";
  std::vector<unsigned char> rgba(static_cast<size_t>(width) * height * 4);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadBuffer(GL_BACK);
  glReadPixels(0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data());
  if (const GLenum e = glGetError(); e != GL_NO_ERROR)
    return "glReadPixels failed (GL error " + std::to_string(e) + ")";

  const int stride = cairo_format_stride_for_width(CAIRO_FORMAT_RGB24, width);
  std::vector<unsigned char> data(static_cast<size_t>(stride) * height);
  for (int y = 0; y < height; ++y) {
    // GL rows go bottom-up, Cairo's top-down; Cairo's pixels are native-endian 0xXXRRGGBB words.
    const unsigned char* src = &rgba[static_cast<size_t>(height - 1 - y) * width * 4];
    auto* dst = reinterpret_cast<std::uint32_t*>(&data[static_cast<size_t>(y) * stride]);
    for (int x = 0; x < width; ++x)
      dst[x] = 0xFF000000u | (std::uint32_t(src[4 * x]) << 16) | (std::uint32_t(src[4 * x + 1]) << 8) | src[4 * x + 2];
  }
  cairo_surface_t* surface =
      cairo_image_surface_create_for_data(data.data(), CAIRO_FORMAT_RGB24, width, height, stride);
  const std::string tmp = path + ".tmp.png";
  cairo_status_t status = cairo_surface_status(surface);
  if (status == CAIRO_STATUS_SUCCESS) status = cairo_surface_write_to_png(surface, tmp.c_str());
  cairo_surface_destroy(surface);
  if (status != CAIRO_STATUS_SUCCESS) {
    std::remove(tmp.c_str());
    return "cannot write '" + path + "': " + cairo_status_to_string(status);
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    return "cannot write '" + path + "': " + std::strerror(errno);
  }
  return "";
}

} // namespace softmanip::viewer
