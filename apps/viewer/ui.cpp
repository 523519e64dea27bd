// Dear ImGui panel, legend, status line and scene overlays (see ui.hpp).

#include "ui.hpp"

#include "softmanip/energy/material.hpp"

#include "softmanip/render/colormap.hpp" // the library's viridis table, as in the Cairo renderer

#include <imgui.h>
#include <imgui_stdlib.h>

#include <algorithm>
#include <array>
#include <cfloat>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <string>
#include <tuple>
#include <vector>

namespace softmanip::viewer {

namespace {

using render_detail::Rgb;

// The pictures' palette (softmanip/render/colormap.hpp), plus the viewer's own highlight.
using namespace render_detail;
constexpr Rgb kHandleActive{1.0, 0.55, 0.20};
constexpr Rgb kRegionOutline{0.12, 0.12, 0.12};
const ImVec4 kErrorColor{0.80f, 0.05f, 0.05f, 1.0f};
const ImVec4 kOkColor{0.05f, 0.50f, 0.10f, 1.0f};

ImU32 color(const Rgb& c, double alpha = 1.0) {
  auto b = [](double v) { return static_cast<int>(std::lround(std::clamp(v, 0.0, 1.0) * 255.0)); };
  return IM_COL32(b(c.r), b(c.g), b(c.b), b(alpha));
}

ImVec2 iv(const Vector2d& p) { return {static_cast<float>(p.x()), static_cast<float>(p.y())}; }

/// Dashed line (dash and gap in window units).
void dashed_line(ImDrawList* dl, const Vector2d& a, const Vector2d& b, ImU32 col, float thickness, double dash,
                 double gap) {
  const Vector2d d = b - a;
  const double len = d.norm();
  if (!(len > 0.0) || !std::isfinite(len)) return;
  const Vector2d dir = d / len;
  for (double s = 0.0; s < len; s += dash + gap)
    dl->AddLine(iv(a + s * dir), iv(a + std::min(s + dash, len) * dir), col, thickness);
}

/// An arrow from base to tip (window units), render.cpp's shape: shaft, then a triangular head.
void arrow(ImDrawList* dl, const Vector2d& base, const Vector2d& tip, ImU32 col, double ui) {
  const Vector2d d = tip - base;
  const double len = d.norm();
  if (!(len > 0.0)) return;
  const Vector2d dir = d / len, normal(-dir.y(), dir.x());
  const double head = std::min(16.0 * ui, 0.5 * len);
  const Vector2d neck = tip - head * dir;
  dl->AddLine(iv(base), iv(neck), col, static_cast<float>(3.0 * ui));
  dl->AddTriangleFilled(iv(tip), iv(neck + 0.45 * head * normal), iv(neck - 0.45 * head * normal), col);
}

std::string format_g(double v, const char* fmt = "%.3g") {
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, v);
  return buf;
}

/// Twice the signed area of a polygon (window units, y down: clockwise on screen is positive).
double signed_area2(const std::vector<Vector2d>& p) {
  double a = 0.0;
  for (size_t k = 0; k < p.size(); ++k) {
    const Vector2d& q = p[(k + 1) % p.size()];
    a += p[k].x() * q.y() - p[k].y() * q.x();
  }
  return a;
}

double cross(const Vector2d& a, const Vector2d& b, const Vector2d& c) {
  return (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
}

/// Fills a simple polygon, convex or not (ImGui 1.86 fills convex ones only): ear clipping, the
/// ears drawn without anti-aliasing fringes so translucent fills show no seams between them.
void fill_polygon(ImDrawList* dl, std::vector<Vector2d> p, ImU32 col) {
  if (p.size() < 3) return;
  const double orientation = signed_area2(p) >= 0.0 ? 1.0 : -1.0;
  const ImDrawListFlags flags = dl->Flags;
  dl->Flags &= ~ImDrawListFlags_AntiAliasedFill;
  size_t guard = 0;
  while (p.size() > 3 && guard++ < 4 * p.size() * p.size()) {
    bool clipped = false;
    for (size_t i = 0; i < p.size(); ++i) {
      const Vector2d& a = p[(i + p.size() - 1) % p.size()];
      const Vector2d& b = p[i];
      const Vector2d& c = p[(i + 1) % p.size()];
      if (orientation * cross(a, b, c) <= 0.0) continue; // reflex corner: not an ear
      bool inside = false;
      for (size_t j = 0; j < p.size() && !inside; ++j) {
        const Vector2d& q = p[j];
        if (&q == &a || &q == &b || &q == &c) continue;
        inside = orientation * cross(a, b, q) > 0.0 && orientation * cross(b, c, q) > 0.0 &&
                 orientation * cross(c, a, q) > 0.0;
      }
      if (inside) continue;
      dl->AddTriangleFilled(iv(a), iv(b), iv(c), col);
      p.erase(p.begin() + static_cast<std::ptrdiff_t>(i));
      clipped = true;
      break;
    }
    if (!clipped) break; // degenerate (self-touching) loop: the rest stays unfilled
  }
  if (p.size() == 3) dl->AddTriangleFilled(iv(p[0]), iv(p[1]), iv(p[2]), col);
  dl->Flags = flags;
}

/// A label tag centered at `center`: render.cpp's white box outlined in the actuator's color, the
/// text in a darker shade of it.
void tag_text(ImDrawList* dl, const Vector2d& center, const std::string& text, const Rgb& c, double ui) {
  const ImVec2 size = ImGui::CalcTextSize(text.c_str());
  const float pad = static_cast<float>(4.0 * ui);
  const ImVec2 at{static_cast<float>(center.x()) - 0.5f * size.x, static_cast<float>(center.y()) - 0.5f * size.y};
  dl->AddRectFilled({at.x - pad, at.y - 0.5f * pad}, {at.x + size.x + pad, at.y + size.y + 0.5f * pad},
                    color(kWhite, 0.88));
  dl->AddRect({at.x - pad, at.y - 0.5f * pad}, {at.x + size.x + pad, at.y + size.y + 0.5f * pad}, color(c), 0.0f, 0,
              static_cast<float>(1.2 * ui));
  dl->AddText(at, color(darker(c)), text.c_str());
}

/// A fixed handle: render.cpp's clamp marker, a gray hatched square (no arrow).
void clamp_marker(ImDrawList* dl, const Vector2d& p, double ui) {
  const double r = 7.0 * ui;
  dl->AddRectFilled(iv(p - Vector2d(r, r)), iv(p + Vector2d(r, r)), color(kWhite));
  // Hatching along x + y = o (relative to p), clipped to the square |x|, |y| ≤ r.
  for (int k = -3; k <= 3; ++k) {
    const double o = k * 0.6 * r;
    const double x0 = std::max(-r, o - r), x1 = std::min(r, o + r);
    if (x1 <= x0) continue;
    dl->AddLine(iv(p + Vector2d(x0, o - x0)), iv(p + Vector2d(x1, o - x1)), color(kFixedHandle),
                static_cast<float>(1.3 * ui));
  }
  dl->AddRect(iv(p - Vector2d(r, r)), iv(p + Vector2d(r, r)), color(kFixedHandle), 0.0f, 0,
              static_cast<float>(2.2 * ui));
}

/// An actuator kind's color (its draw style, as in the pictures).
Rgb kind_color(const ActuatorKind& kind) { return {kind.style.color[0], kind.style.color[1], kind.style.color[2]}; }

/// The label "T = …" / "p = …" from the kind's style (render.cpp's: 3 significant digits), every
/// control of the actuator listed.
std::string actuator_label(const App& app, int a) {
  std::string label = std::string(app.session.model().actuators[a]->kind_info().style.label) + " = ";
  for (int c = 0; c < app.session.num_actuator_controls(a); ++c) label += (c ? ", " : "") + format_g(app.session.actuator_value(a, c));
  return label;
}

/// Closed actuators (cavities: translucent fill and outline) under open ones (cables: polyline
/// from the pull point through the body points, wider with tension), with their labels, in their
/// kinds' draw styles; render.cpp draws them alike.
void draw_actuators(const App& app, ImDrawList* dl, double s) {
  const Model& m = app.session.model();
  const Eigen::VectorXd& x = app.session.x();
  std::vector<std::pair<Vector2d, int>> labels;
  for (int pass = 0; pass < 2; ++pass) // closed ones under the open ones
    for (int a = 0; a < app.session.num_actuators(); ++a) {
      const Actuator& act = *m.actuators[a];
      const bool open = !act.kind_info().style.closed;
      const Rgb kind = kind_color(act.kind_info());
      if (open != (pass == 1)) continue;
      std::vector<Vector2d> p;
      bool finite = true;
      for (const Vector2d& w : act.polyline(x)) {
        p.push_back(app.view.world_to_window(w));
        finite = finite && p.back().allFinite();
      }
      if (p.size() < 2 || !finite) continue;
      std::vector<ImVec2> pts;
      for (const Vector2d& q : p)
        pts.push_back(iv(q));
      if (!open) {
        fill_polygon(dl, p, color(kind, kCavityFillAlpha));
        dl->AddPolyline(pts.data(), static_cast<int>(pts.size()), color(kind), ImDrawFlags_Closed,
                        static_cast<float>(2.2 * s));
        Vector2d centroid = Vector2d::Zero();
        for (const Vector2d& q : p)
          centroid += q;
        labels.push_back({centroid / static_cast<double>(p.size()), a});
        continue;
      }
      const double width = cable_line_width(app.session.actuator_value(a), app.session.force_scale()) * s;
      dl->AddPolyline(pts.data(), static_cast<int>(pts.size()), color(kind), ImDrawFlags_None,
                      static_cast<float>(width));
      for (const Vector2d& q : p)
        dl->AddCircleFilled(iv(q), static_cast<float>(3.0 * s), color(kind), 12);
      // The label above the middle of the polyline (by arc length).
      double total = 0.0;
      for (size_t k = 0; k + 1 < p.size(); ++k)
        total += (p[k + 1] - p[k]).norm();
      Vector2d mid = p.front();
      double walked = 0.0;
      for (size_t k = 0; k + 1 < p.size(); ++k) {
        const double len = (p[k + 1] - p[k]).norm();
        if (walked + len >= 0.5 * total && len > 0.0) {
          mid = p[k] + (0.5 * total - walked) / len * (p[k + 1] - p[k]);
          break;
        }
        walked += len;
      }
      labels.push_back({mid - Vector2d(0.0, 14.0 * s), a});
    }
  for (const auto& [at, a] : labels) tag_text(dl, at, actuator_label(app, a), kind_color(m.actuators[a]->kind_info()), s);
}

/// The outlines of the material regions: every edge between triangles of different regions, and
/// the boundary edges of triangles outside region 0, in a dark grey over the energy colours.
void draw_region_outlines(const App& app, ImDrawList* dl, double s) {
  const Model& m = app.session.model();
  if (m.num_regions() < 2) return;
  const Eigen::VectorXd& x = app.session.x();
  struct Side {
    int a, b, region;
    bool operator<(const Side& o) const { return std::tie(a, b, region) < std::tie(o.a, o.b, o.region); }
  };
  std::vector<Side> sides;
  sides.reserve(3 * m.triangles.size());
  for (std::size_t t = 0; t < m.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k) {
      const int a = m.triangles[t][k], b = m.triangles[t][(k + 1) % 3];
      sides.push_back({std::min(a, b), std::max(a, b), m.region(t)});
    }
  std::sort(sides.begin(), sides.end());
  for (std::size_t i = 0; i < sides.size();) {
    std::size_t j = i + 1;
    while (j < sides.size() && sides[j].a == sides[i].a && sides[j].b == sides[i].b) ++j;
    // An interior edge inside one region has two equal sides; draw the rest.
    const bool outline = j - i == 1 ? sides[i].region != 0 : sides[i].region != sides[j - 1].region;
    if (outline)
      dl->AddLine(iv(app.view.world_to_window(node(x, sides[i].a))), iv(app.view.world_to_window(node(x, sides[i].b))),
                  color(kRegionOutline, 0.9), static_cast<float>(1.6 * s));
    i = j;
  }
}

void draw_overlays(const App& app, const UiState& ui) {
  ImDrawList* dl = ImGui::GetBackgroundDrawList();
  const double s = app.view.geometry().ui_scale();
  const Model& m = app.session.model();
  const Eigen::VectorXd& x = app.session.x();
  auto W = [&](const Vector2d& world) { return app.view.world_to_window(world); };

  if (ui.draw_regions) draw_region_outlines(app, dl, s);
  if (ui.draw_actuators) draw_actuators(app, dl, s);

  if (ui.draw_pins && !m.pins.empty()) {
    const Eigen::VectorXd anchors = pin_anchors(m, app.session.control());
    for (size_t j = 0; j < m.pins.size(); ++j) {
      const Vector2d a = W(anchors.segment<2>(2 * j)), n = W(node(x, m.pins[j].node));
      dl->AddLine(iv(a), iv(n), color(kPin, 0.8), static_cast<float>(1.0 * s));
    }
    for (size_t j = 0; j < m.pins.size(); ++j)
      dl->AddCircleFilled(iv(W(anchors.segment<2>(2 * j))), static_cast<float>(2.6 * s), color(kPin), 12);
  }

  if (ui.draw_features) {
    const std::vector<Vector2d> features = app.session.feature_positions();
    const auto& targets = app.session.targets();
    const size_t F = std::min(features.size(), targets.size());
    for (size_t f = 0; f < F; ++f)
      dashed_line(dl, W(features[f]), W(targets[f]), color(kCorrespondence), static_cast<float>(1.2 * s), 5.0 * s,
                  4.0 * s);
    for (size_t f = 0; f < targets.size(); ++f) {
      const bool active = (app.view.drag().kind == DragKind::move_target && app.view.drag().index == static_cast<int>(f)) ||
                          (app.view.hover().kind == PickKind::target && app.view.hover().index == static_cast<int>(f));
      dl->AddCircle(iv(W(targets[f])), static_cast<float>((active ? 9.0 : 7.5) * s), color(kTarget), 32,
                    static_cast<float>((active ? 3.0 : 2.2) * s));
    }
    for (const Vector2d& p : features) {
      dl->AddCircleFilled(iv(W(p)), static_cast<float>(4.2 * s), color(kFeature), 24);
      dl->AddCircle(iv(W(p)), static_cast<float>(4.2 * s), color(kFeatureOutline), 24, static_cast<float>(1.0 * s));
    }
  }

  for (int h = 0; h < m.num_handles(); ++h) {
    if (!app.session.handle_movable(h)) {
      clamp_marker(dl, W(app.session.handle_center(h)), s);
      continue;
    }
    const Drag& d = app.view.drag();
    const Pick& p = app.view.hover();
    const bool rotating = (d.kind == DragKind::rotate_handle && d.index == h) ||
                          (d.kind == DragKind::none && p.kind == PickKind::handle_tip && p.index == h);
    const bool moving = (d.kind == DragKind::translate_handle && d.index == h) ||
                        (d.kind == DragKind::none && p.kind == PickKind::handle_center && p.index == h);
    const Vector2d base = W(app.session.handle_center(h)), tip = W(app.session.handle_tip(h));
    arrow(dl, base, tip, color(rotating ? kHandleActive : kHandle), s);
    if (rotating) dl->AddCircle(iv(tip), static_cast<float>(kPickRadius * s), color(kHandleActive, 0.8), 32, 1.5f * s);
    dl->AddCircleFilled(iv(base), static_cast<float>(6.0 * s), color(kWhite), 24);
    dl->AddCircle(iv(base), static_cast<float>(6.0 * s), color(moving ? kHandleActive : kHandle), 24,
                  static_cast<float>((moving ? 3.5 : 2.5) * s));
  }
}

void draw_legend(const App& app, const UiState& ui) {
  const double s = app.view.geometry().ui_scale();
  const Vector2d Wsz = app.view.geometry().window_size;
  const float w = static_cast<float>(kLegendWidth * s), h = static_cast<float>(Wsz.y() - kStatusHeight * s);
  ImGui::SetNextWindowPos({static_cast<float>(Wsz.x()) - w, 0.0f});
  ImGui::SetNextWindowSize({w, h});
  const ImGuiWindowFlags flags = ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoInputs |
                                 ImGuiWindowFlags_NoSavedSettings | ImGuiWindowFlags_NoFocusOnAppearing |
                                 ImGuiWindowFlags_NoNav;
  // A translucent white card: content panned under the legend stays faintly visible.
  ImGui::PushStyleColor(ImGuiCol_WindowBg, ImVec4(1.0f, 1.0f, 1.0f, 0.85f));
  ImGui::PushStyleVar(ImGuiStyleVar_WindowBorderSize, 0.0f);
  ImGui::Begin("##legend", nullptr, flags);
  ImGui::PopStyleVar();
  ImGui::PopStyleColor();
  ImDrawList* dl = ImGui::GetWindowDrawList();
  const ImVec2 o = ImGui::GetWindowPos();
  const float font = ImGui::GetFontSize();
  const float bar_w = static_cast<float>(18.0 * s), x0 = o.x + static_cast<float>(16.0 * s);
  // What else the scene shows: each actuator kind present (in table order), fixed handles (one row
  // each under the bar).
  std::vector<const ActuatorKind*> kinds;
  bool clamps = false;
  if (ui.draw_actuators)
    for (const ActuatorKind* kind : actuator_kinds())
      for (const auto& a : app.session.model().actuators)
        if (&a->kind_info() == kind) {
          kinds.push_back(kind);
          break;
        }
  for (int hh = 0; hh < app.session.model().num_handles(); ++hh)
    clamps = clamps || !app.session.handle_movable(hh);
  // The bar leaves room for those rows, so a short window does not cut them off.
  const LegendLayout layout = legend_layout(h, font, static_cast<int>(kinds.size()) + int(clamps));
  const float top = o.y + static_cast<float>(layout.bar_top), bottom = o.y + static_cast<float>(layout.bar_bottom);
  if (ui.mesh.color_by_energy) {
    dl->AddText({x0, top - 3.2f * font}, color(kText), "energy");
    dl->AddText({x0, top - 2.1f * font}, color(kText), "density \u03A8");
    const auto& table = render_detail::kViridis;
    const int n = static_cast<int>(table.size()) - 1;
    for (int i = 0; i < n; ++i) {
      const float y_lo = bottom - (bottom - top) * i / n, y_hi = bottom - (bottom - top) * (i + 1) / n;
      const ImU32 c_lo = color(table[i]), c_hi = color(table[i + 1]);
      dl->AddRectFilledMultiColor({x0, y_hi}, {x0 + bar_w, y_lo}, c_hi, c_hi, c_lo, c_lo);
    }
    dl->AddRect({x0, top}, {x0 + bar_w, bottom}, color(kText, 0.8), 0.0f, 0, 1.0f);
    // The pictures' range (energy_color_range): [0, 98th percentile], "at rest" when Ψ is round-off.
    const EnergyColorRange& range = app.session.energy_range();
    const float label_x = x0 + bar_w + 5.0f * static_cast<float>(s);
    if (range.at_rest) {
      dl->AddText({x0, bottom + 0.4f * font}, color(kText), "at rest");
    } else {
      const std::string hi = format_g(range.hi), mid = format_g(0.5 * (range.lo + range.hi));
      dl->AddText({label_x, top - 0.5f * font}, color(kText), hi.c_str());
      dl->AddText({label_x, 0.5f * (top + bottom) - 0.5f * font}, color(kText), mid.c_str());
      if (range.clipped_high) {
        const std::string max = "max " + format_g(range.max);
        dl->AddTriangleFilled({x0, top}, {x0 + bar_w, top}, {x0 + 0.5f * bar_w, top - 0.7f * font},
                              color(render_detail::kViridis.back()));
        dl->AddText({x0 - 4.0f * static_cast<float>(s), bottom + 0.4f * font}, color(kText, 0.8), max.c_str());
      }
    }
    dl->AddText({label_x, bottom - 0.5f * font}, color(kText), "0");
    if (app.session.any_inverted()) {
      const float y = bottom + 2.2f * font;
      dl->AddRectFilled({x0, y}, {x0 + bar_w, y + font}, color(kInverted));
      dl->AddText({x0 + bar_w + 5.0f * static_cast<float>(s), y}, color(kText), "inverted");
    }
  }
  float y = o.y + static_cast<float>(layout.rows_top);
  const float text_x = x0 + bar_w + 5.0f * static_cast<float>(s);
  for (const ActuatorKind* kind : kinds) { // "cable, T": a line for an open kind, a box for a closed one
    const Rgb c = kind_color(*kind);
    if (!kind->style.closed) {
      dl->AddLine({x0 - 4.0f * static_cast<float>(s), y + 0.5f * font}, {x0 + bar_w, y + 0.5f * font}, color(c),
                  static_cast<float>(3.0 * s));
    } else {
      dl->AddRectFilled({x0, y}, {x0 + bar_w, y + font}, color(c, kCavityFillAlpha));
      dl->AddRect({x0, y}, {x0 + bar_w, y + font}, color(c), 0.0f, 0, static_cast<float>(2.0 * s));
    }
    const std::string text = std::string(kind->name) + ", " + kind->style.label;
    dl->AddText({text_x, y}, color(kText), text.c_str());
    y += static_cast<float>(kLegendRow) * font;
  }
  if (clamps) {
    clamp_marker(dl, {x0 + 0.5 * bar_w, y + 0.5 * font}, s);
    dl->AddText({text_x, y}, color(kText), "fixed");
  }
  ImGui::End();
}

void draw_status(const App& app, const UiState& ui) {
  const double s = app.view.geometry().ui_scale();
  const Vector2d Wsz = app.view.geometry().window_size;
  (void)Wsz;
  (void)s;
  const Rect r = app.view.status_rect_window(); // the whole width: the panel ends above it
  ImGui::SetNextWindowPos(iv(r.lo));
  ImGui::SetNextWindowSize(iv(r.hi - r.lo));
  const ImGuiWindowFlags flags = ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoInputs |
                                 ImGuiWindowFlags_NoSavedSettings | ImGuiWindowFlags_NoFocusOnAppearing |
                                 ImGuiWindowFlags_NoNav;
  ImGui::Begin("##status", nullptr, flags);
  const SolveStatus& st = app.session.status();
  const char* what = app.session.mode() == Mode::manipulate ? "manipulate (IK)"
                     : app.session.dynamics()               ? (app.session.slow_motion() ? "dynamics, slow motion" : "dynamics")
                                                    : "statics";
  // The fields by importance; those that do not fit the window's width are left out (timings first).
  char buf[160];
  std::vector<std::pair<int, std::string>> fields; // (priority: lower is dropped first, text)
  std::snprintf(buf, sizeof buf, "%s%s%s", what, app.session.parameters().gravity ? "" : ", no gravity",
                app.session.paused() ? ", PAUSED" : "");
  fields.push_back({9, buf});
  // Settled in manipulate mode: reached, or not reachable (best fit found), as the CLI says.
  if (const std::string outcome = app.session.ik_outcome(); !outcome.empty()) fields.push_back({8, outcome});
  std::snprintf(buf, sizeof buf, "O %.3e", app.session.objective());
  fields.push_back({5, buf});
  std::snprintf(buf, sizeof buf, "|grad E| %.2e", st.gradient_norm);
  fields.push_back({4, buf});
  std::snprintf(buf, sizeof buf, "Newton %d it", st.frame_iterations);
  fields.push_back({3, buf});
  std::snprintf(buf, sizeof buf, "solver %.1f ms", ui.solver_ms);
  fields.push_back({2, buf});
  std::snprintf(buf, sizeof buf, "frame %.1f ms", ui.frame_ms);
  fields.push_back({1, buf});
  const float avail = ImGui::GetContentRegionAvail().x;
  const std::string failure = st.failure.empty() ? "" : " | " + st.failure;
  auto joined = [&](int min_priority) {
    std::string text;
    for (const auto& [priority, t] : fields)
      if (priority >= min_priority) text += (text.empty() ? "" : " | ") + t;
    return text;
  };
  int min_priority = 0;
  while (min_priority < 9 && ImGui::CalcTextSize((joined(min_priority) + failure).c_str()).x > avail)
    ++min_priority;
  ImGui::TextUnformatted(joined(min_priority).c_str());
  if (!st.failure.empty()) {
    ImGui::SameLine(0.0f, 0.0f);
    ImGui::TextColored(kErrorColor, "%s", failure.c_str());
  }
  ImGui::End();
}

bool log_slider(const char* label, double& v, double lo, double hi, const char* fmt = "%.4g") {
  return ImGui::SliderScalar(label, ImGuiDataType_Double, &v, &lo, &hi, fmt, ImGuiSliderFlags_Logarithmic);
}

template <class E, size_t N> bool enum_combo(const char* label, E& value, const E (&options)[N]) {
  bool changed = false;
  if (ImGui::BeginCombo(label, to_string(value))) {
    for (E o : options) {
      if (ImGui::Selectable(to_string(o), o == value)) {
        value = o;
        changed = true;
      }
    }
    ImGui::EndCombo();
  }
  return changed;
}

void file_row(const char* id, std::string& path, const char* button, float ui, const std::function<void()>& action) {
  ImGui::PushID(id);
  const float bw = ImGui::CalcTextSize(button).x + 2.0f * ImGui::GetStyle().FramePadding.x;
  ImGui::SetNextItemWidth(
      std::max(40.0f * ui, ImGui::GetContentRegionAvail().x - bw - ImGui::GetStyle().ItemSpacing.x));
  const bool enter = ImGui::InputText("##path", &path, ImGuiInputTextFlags_EnterReturnsTrue);
  ImGui::SameLine();
  if (ImGui::Button(button) || enter) action();
  ImGui::PopID();
}

void help_section() {
  ImGui::TextWrapped("Mouse: left-drag a handle's white center to translate it, the tip of its arrow to "
                     "rotate it (simulate mode; gray hatched squares are fixed handles, clamps that do not move); left-drag a red target ring to move it (both modes; in "
                     "manipulate mode the optimizer follows live, warm-started). Right or middle drag pans, "
                     "the wheel zooms around the cursor.");
  if (ImGui::BeginTable("keys", 2, ImGuiTableFlags_SizingFixedFit | ImGuiTableFlags_RowBg)) {
    for (const ShortcutHelp& k : kShortcuts) {
      ImGui::TableNextRow();
      ImGui::TableNextColumn();
      ImGui::TextUnformatted(k.key);
      ImGui::TableNextColumn();
      ImGui::TextUnformatted(k.action);
    }
    ImGui::TableNextRow();
    ImGui::TableNextColumn();
    ImGui::TextUnformatted("Esc");
    ImGui::TableNextColumn();
    ImGui::TextUnformatted("quit (also closing the window)");
    ImGui::EndTable();
  }
  ImGui::TextWrapped("Space switches between simulating (you hold the handles) and manipulating (you hold "
                     "the targets, the optimizer moves the handles and sets the cable tensions and cavity pressures within "
                     "their ranges). Shortcuts are ignored while typing in "
                     "a text field.");
}

/// The objective per IK iteration on a log axis: a frame with decade ticks (1e-6, …) on the left and
/// iteration ticks below; the label and the current value sit above the frame, never over the curve.
void objective_plot(const std::vector<double>& log, float s) {
  if (log.empty())
    ImGui::TextUnformatted("objective O (log axis): no iterations yet");
  else
    ImGui::Text("objective O (log axis), now %.3e", log.back());
  const ObjectivePlotAxes ax = objective_plot_axes(log);
  const float font = ImGui::GetFontSize();
  const ImVec2 p0 = ImGui::GetCursorScreenPos();
  const float w = ImGui::GetContentRegionAvail().x, h = 120.0f * s;
  ImGui::Dummy({w, h});
  ImDrawList* dl = ImGui::GetWindowDrawList();
  char label[32];
  float label_w = 0.0f;
  for (int k : ax.y_ticks) {
    std::snprintf(label, sizeof label, "1e%d", k);
    label_w = std::max(label_w, ImGui::CalcTextSize(label).x);
  }
  const float x0 = p0.x + label_w + 6.0f * s, x1 = p0.x + w - 6.0f * s;
  const float y0 = p0.y + 0.5f * font, y1 = p0.y + h - font - 4.0f * s;
  if (!(x1 > x0 + 10.0f && y1 > y0 + 10.0f)) return;
  dl->AddRectFilled({x0, y0}, {x1, y1}, color(kWhite));
  auto px = [&](double it) { return x0 + static_cast<float>(it / ax.x_max) * (x1 - x0); };
  auto py = [&](double l) {
    const double t = (l - ax.decade_lo) / (ax.decade_hi - ax.decade_lo);
    return y1 - static_cast<float>(std::clamp(t, 0.0, 1.0)) * (y1 - y0);
  };
  for (int k : ax.y_ticks) {
    const float y = py(k);
    dl->AddLine({x0, y}, {x1, y}, IM_COL32(225, 225, 225, 255));
    std::snprintf(label, sizeof label, "1e%d", k);
    const ImVec2 size = ImGui::CalcTextSize(label);
    dl->AddText({x0 - 3.0f * s - size.x, y - 0.5f * size.y}, color(kText), label);
  }
  for (int it : ax.x_ticks) {
    const float x = px(it);
    dl->AddLine({x, y1}, {x, y1 + 3.0f * s}, color(kText));
    std::snprintf(label, sizeof label, "%d", it);
    const ImVec2 size = ImGui::CalcTextSize(label);
    dl->AddText({std::clamp(x - 0.5f * size.x, x0 - 0.5f * size.x, x1 - size.x), y1 + 3.0f * s}, color(kText), label);
  }
  dl->AddRect({x0, y0}, {x1, y1}, color(kText, 0.7));
  std::vector<ImVec2> pts;
  for (size_t i = 0; i < log.size(); ++i)
    if (std::isfinite(log[i])) pts.push_back({px(static_cast<double>(i)), py(std::log10(std::max(log[i], 1e-300)))});
  if (pts.size() >= 2)
    dl->AddPolyline(pts.data(), static_cast<int>(pts.size()), color(render_detail::series_color(0)), ImDrawFlags_None,
                    1.5f * s);
  else if (pts.size() == 1)
    dl->AddCircleFilled(pts[0], 2.5f * s, color(render_detail::series_color(0)));
}

void draw_panel(App& app, UiState& ui) {
  const float s = static_cast<float>(app.view.geometry().ui_scale());
  const Vector2d Wsz = app.view.geometry().window_size;
  // Resizable by its right edge (the height is the window's above the status line) and
  // collapsible by its title bar; the app keeps the width and refits the view when it changes.
  const float height = static_cast<float>(Wsz.y() - kStatusHeight * s);
  const float max_w = std::max(static_cast<float>(kMinPanelWidth) * s, static_cast<float>(kMaxPanelFraction * Wsz.x()));
  ImGui::SetNextWindowPos({0.0f, 0.0f});
  ImGui::SetNextWindowCollapsed(app.view.panel().collapsed, ImGuiCond_Once);
  ImGui::SetNextWindowSize({static_cast<float>(app.view.panel_width()) * s, height}, ImGuiCond_Once);
  ImGui::SetNextWindowSizeConstraints({std::min(static_cast<float>(kMinPanelWidth) * s, max_w), height}, {max_w, height});
  const bool open = ImGui::Begin("softmanip-viewer", nullptr,
                                 ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoSavedSettings |
                                     ImGuiWindowFlags_NoBringToFrontOnFocus);
  app.view.set_panel(ImGui::GetWindowWidth() / s, ImGui::IsWindowCollapsed());
  if (!open) {
    ImGui::End();
    return;
  }
  ImGui::PushItemWidth(0.55f * ImGui::GetWindowWidth());
  const Model& m = app.session.model();
  ImGui::TextWrapped("%s: %d triangles, %d nodes, %d handles, %d features", app.session.scene_name().c_str(),
                     static_cast<int>(m.triangles.size()), m.num_nodes, m.num_handles(),
                     static_cast<int>(app.session.targets().size()));
  // A failed Load (or Save) shows here, where it is seen, until dismissed or the next success.
  if (ui.message_is_error && !ui.message.empty()) {
    ImGui::PushStyleColor(ImGuiCol_ChildBg, ImVec4(1.0f, 0.90f, 0.90f, 1.0f));
    ImGui::PushStyleColor(ImGuiCol_Text, kErrorColor);
    ImGui::TextWrapped("%s", ui.message.c_str());
    ImGui::PopStyleColor(2);
    if (ImGui::SmallButton("dismiss")) {
      ui.message.clear();
      ui.message_is_error = false;
    }
  }

  int mode = app.session.mode() == Mode::simulate ? 0 : 1;
  if (ImGui::RadioButton("Simulate", &mode, 0)) app.session.set_mode(Mode::simulate);
  ImGui::SameLine();
  if (ImGui::RadioButton("Manipulate", &mode, 1)) app.session.set_mode(Mode::manipulate);
  ImGui::SameLine();
  ImGui::TextDisabled("[Space]");
  if (ImGui::Button(app.session.paused() ? "Run [p]" : "Pause [p]")) app.session.set_paused(!app.session.paused());
  ImGui::SameLine();
  if (ImGui::Button("Step [n]")) app.session.single_step();
  ImGui::SameLine();
  if (ImGui::Button("Reset [r]")) app.session.reset();
  ImGui::SameLine();
  if (ImGui::Button("Fit [f]")) app.view.fit_view();

  const SolveStatus& st = app.session.status();
  if (!st.failure.empty()) {
    ImGui::PushStyleColor(ImGuiCol_Text, kErrorColor);
    ImGui::TextWrapped("%s", st.failure.c_str());
    ImGui::PopStyleColor();
    ImGui::TextWrapped("(the last good state is shown; %d failed solves so far)", st.failures);
  }
  ImGui::Separator();

  if (ImGui::CollapsingHeader("Simulation", ImGuiTreeNodeFlags_DefaultOpen)) {
    bool dyn = app.session.dynamics(), slow = app.session.slow_motion();
    if (ImGui::Checkbox("dynamics [d]", &dyn)) app.session.set_dynamics(dyn);
    ImGui::SameLine();
    bool grav = app.session.parameters().gravity;
    if (ImGui::Checkbox("gravity [g]", &grav)) app.session.set_gravity(grav);
    ImGui::SameLine();
    if (ImGui::Checkbox("slow [s]", &slow)) app.session.set_slow_motion(slow);
    Parameters p = app.session.parameters();
    bool changed = false;
    if (ImGui::BeginCombo("material", p.material.model.c_str())) {
      for (const MaterialModelInfo& m : material_models())
        if (ImGui::Selectable(m.name, p.material.model == m.name)) {
          changed |= p.material.model != m.name;
          if (p.material.model != m.name) p.material = p.material.with_model(m.name); // keeps μ, κ by name
        }
      ImGui::EndCombo();
    }
    // One slider per declared parameter of the model (its name and unit; the description on hover).
    if (const MaterialModelInfo* info = p.material.info())
      for (std::size_t i = 0; i < info->parameters.size() && i < p.material.values.size(); ++i) {
        const MaterialParameter& param = info->parameters[i];
        const std::string label = std::string(param.name) + " [" + param.unit + "]";
        changed |= log_slider(label.c_str(), p.material.values[i], 1.0, 1e6);
        if (ImGui::IsItemHovered()) ImGui::SetTooltip("%s (%s)", param.description, param.bounds_text().c_str());
      }
    ImGui::BeginDisabled(p.exact_pins); // springs only
    changed |= log_slider("pin stiffness", p.pin_stiffness, 1e1, 1e9);
    ImGui::EndDisabled();
    changed |= ImGui::Checkbox("exact pins (on the anchors, no springs)", &p.exact_pins);
    changed |= log_slider("time step h", p.timestep, 1e-4, 0.1);
    if (changed) app.session.set_parameters(p);
    if (!app.session.parameter_notice().empty())
      ImGui::TextColored(ImVec4(1.0f, 0.45f, 0.35f, 1.0f), "%s", app.session.parameter_notice().c_str());
    NewtonSettings& ns = app.session.newton_settings();
    ImGui::SliderInt("Newton max it", &ns.max_iterations, 1, 200);
    log_slider("Newton tol (rel)", ns.tolerance, 1e-13, 1e-3, "%.1e");
    ImGui::Text("last solve: %d it, |grad E| = %.3e", st.iterations, st.gradient_norm);
    if (!st.message.empty()) ImGui::TextDisabled("%s", st.message.c_str());
  }

  if (app.session.num_actuators() > 0 && ImGui::CollapsingHeader("Actuators", ImGuiTreeNodeFlags_DefaultOpen)) {
    const bool simulate = app.session.mode() == Mode::simulate;
    if (!simulate) ImGui::TextDisabled("set by the optimizer (read-only while manipulating)");
    ImGui::BeginDisabled(!simulate);
    for (int a = 0; a < app.session.num_actuators(); ++a)
      for (int c = 0; c < app.session.num_actuator_controls(a); ++c) { // one slider per control
        const ControlSpec& spec = app.session.actuator_spec(a, c);
        const Range r = app.session.actuator_slider_range(a, c);
        double v = app.session.actuator_value(a, c);
        ImGui::PushID(a);
        ImGui::PushID(c);
        // Each slider sets its entry of u; the next frame re-solves, as a handle drag does.
        if (ImGui::SliderScalar(spec.name.c_str(), ImGuiDataType_Double, &v, &r.lower, &r.upper, "%.4g"))
          app.session.set_actuator_value(a, v, c);
        ImGui::PopID();
        ImGui::PopID();
      }
    ImGui::EndDisabled();
    double factor = app.session.actuator_span_factor();
    static constexpr double kFactorMin = 0.1, kFactorMax = 1e4;
    if (log_slider("span (x weight)", factor, kFactorMin, kFactorMax, "%.3g")) app.session.set_actuator_span_factor(factor);
    if (ImGui::IsItemHovered())
      ImGui::SetTooltip("slider ends where a range is unbounded: this many body weights (W = %.3g) of force;\n"
                        "pressures: that force over the cavity's size sqrt(area)",
                        app.session.force_scale());
  }

  if (ImGui::CollapsingHeader("Manipulation", ImGuiTreeNodeFlags_DefaultOpen)) {
    IkSettings s_ik = app.session.ik_settings();
    bool changed = false;
    static constexpr IkMethod kMethods[] = {IkMethod::gauss_newton, IkMethod::gradient_descent, IkMethod::lbfgs};
    static constexpr GradientPath kPaths[] = {GradientPath::fd_objective,  GradientPath::fd_pieces,
                                              GradientPath::analytic_dOdx, GradientPath::solve_dxdu,
                                              GradientPath::analytic,      GradientPath::adjoint};
    static constexpr RegularizerKind kKinds[] = {RegularizerKind::rigidity, RegularizerKind::elastic};
    changed |= enum_combo("optimizer", s_ik.method, kMethods);
    changed |= enum_combo("gradient path", s_ik.gradient, kPaths);
    static double last_weight = kDefaultRegularizerWeight;
    bool reg_on = s_ik.regularizer.weight > 0.0;
    if (ImGui::Checkbox("regularizer", &reg_on)) {
      if (!reg_on) last_weight = s_ik.regularizer.weight;
      s_ik.regularizer.weight = reg_on ? last_weight : 0.0;
      changed = true;
    }
    if (reg_on) {
      ImGui::SameLine();
      changed |= ImGui::Checkbox("continuation", &s_ik.regularizer.continuation);
      changed |= enum_combo("kind", s_ik.regularizer.kind, kKinds);
      changed |= log_slider("weight", s_ik.regularizer.weight, 1e-8, 1e3);
    }
    changed |= ImGui::SliderInt("max iterations", &s_ik.max_iterations, 1, 2000);
    if (changed) app.session.set_ik_settings(s_ik);
    double budget_ms = 1e3 * app.session.frame_budget();
    static constexpr double kBudgetMin = 1.0, kBudgetMax = 100.0;
    if (ImGui::SliderScalar("budget [ms/frame]", ImGuiDataType_Double, &budget_ms, &kBudgetMin, &kBudgetMax, "%.0f"))
      app.session.set_frame_budget(1e-3 * budget_ms);

    const IkStatus& ik = app.session.ik_status();
    if (app.session.mode() == Mode::manipulate) {
      objective_plot(app.session.objective_log(), s);
      ImGui::Text("iterations %d (restarts %d, snap-throughs %d)", ik.iterations, ik.restarts, ik.snaps);
      if (!ik.message.empty()) {
        if (ik.error) ImGui::PushStyleColor(ImGuiCol_Text, kErrorColor);
        ImGui::TextWrapped("%s", ik.message.c_str());
        if (ik.error) ImGui::PopStyleColor();
      }
    } else {
      ImGui::TextDisabled("Space: manipulate (drag the targets)");
    }
  }

  if (ImGui::CollapsingHeader("View")) {
    ImGui::Checkbox("energy colors", &ui.mesh.color_by_energy);
    ImGui::SameLine();
    ImGui::Checkbox("edges", &ui.mesh.edges);
    if (ImGui::IsItemHovered()) ImGui::SetTooltip("hidden while edges are shorter than 4 pixels on screen: zoom in");
    ImGui::Checkbox("pins", &ui.draw_pins);
    ImGui::SameLine();
    ImGui::Checkbox("features and targets", &ui.draw_features);
    ImGui::Checkbox("actuators", &ui.draw_actuators);
    if (app.session.model().num_regions() > 1) {
      ImGui::SameLine();
      ImGui::Checkbox("material regions", &ui.draw_regions);
    }
    bool keep = app.view.panel().keep_in_view;
    if (ImGui::Checkbox("keep in view", &keep)) app.view.set_keep_in_view(keep);
    if (ImGui::IsItemHovered())
      ImGui::SetTooltip("the view follows the body, handles and targets (pans back or zooms out when they leave it);\n"
                        "paused while you pan or zoom yourself: Fit [f] resumes it");
    if (ImGui::Button("Fit to view [f]")) app.view.fit_view();
    ImGui::SameLine();
    ImGui::TextDisabled("%.4g px / unit", app.view.window_pixels_per_unit());
  }

  if (ImGui::CollapsingHeader("Derivative checks")) {
    if (ImGui::Button("Check energy gradient / Hessian")) app.session.start_energy_check();
    if (app.session.energy_check_running()) {
      ImGui::SameLine();
      ImGui::TextDisabled("running...");
    }
    if (const auto& r = app.session.energy_check()) {
      if (!r->error.empty()) {
        ImGui::TextColored(kErrorColor, "%s", r->error.c_str());
      } else {
        ImGui::TextDisabled("%s (%.2f s), central differences", r->where.c_str(), r->seconds);
        if (ImGui::BeginTable("energy_checks", 6, ImGuiTableFlags_Borders | ImGuiTableFlags_SizingStretchProp)) {
          for (const char* h : {"term", "grad abs", "grad rel", "hess abs", "hess rel", ""})
            ImGui::TableSetupColumn(h);
          ImGui::TableHeadersRow();
          for (const DerivativeCheck& c : r->checks) {
            ImGui::TableNextRow();
            ImGui::TableNextColumn();
            ImGui::TextUnformatted(c.term.c_str());
            for (double v : {c.gradient_abs_error, c.gradient_rel_error, c.hessian_abs_error, c.hessian_rel_error}) {
              ImGui::TableNextColumn();
              ImGui::Text("%.1e", v);
            }
            ImGui::TableNextColumn();
            ImGui::TextColored(c.passed ? kOkColor : kErrorColor, c.passed ? "pass" : "FAIL");
          }
          ImGui::EndTable();
        }
      }
    }
    if (ImGui::Button("Check dO/du, every path")) app.session.start_gradient_check();
    if (app.session.gradient_check_running()) {
      ImGui::SameLine();
      ImGui::TextDisabled("running...");
    }
    if (const auto& r = app.session.gradient_check()) {
      if (!r->error.empty()) {
        ImGui::TextColored(kErrorColor, "%s", r->error.c_str());
      } else {
        ImGui::TextDisabled("O = %.3e (%.2f s); relative to fd-objective, pass: rel <= %.0e (check-gradient's criterion)",
                            r->objective, r->seconds, r->tolerance);
        if (r->too_small)
          ImGui::TextColored(ImVec4(0.65f, 0.40f, 0.0f, 1.0f),
                             "|dO/du| = %.1e is too small to judge: the finite differences' own error (%.1e) "
                             "could exceed the tolerance, as at an optimum; check away from it",
                             r->reference_norm, r->noise_floor * r->tolerance);
        else
          ImGui::TextColored(r->all_passed() ? kOkColor : kErrorColor, "%s",
                             r->all_passed() ? "all paths agree" : "SOME PATHS DISAGREE");
        if (ImGui::BeginTable("gradient_checks", 5, ImGuiTableFlags_Borders | ImGuiTableFlags_SizingStretchProp)) {
          for (const char* h : {"path", "rel error", "abs error", "ms", ""})
            ImGui::TableSetupColumn(h);
          ImGui::TableHeadersRow();
          for (const GradientPathCheck& c : r->paths) {
            ImGui::TableNextRow();
            ImGui::TableNextColumn();
            ImGui::TextUnformatted(to_string(c.path));
            if (!c.error.empty()) {
              ImGui::TableNextColumn();
              ImGui::TextColored(kErrorColor, "failed");
              if (ImGui::IsItemHovered()) ImGui::SetTooltip("%s", c.error.c_str());
              ImGui::TableNextColumn();
              ImGui::TableNextColumn();
              ImGui::TableNextColumn();
              continue;
            }
            ImGui::TableNextColumn();
            const bool reference = c.path == GradientPath::fd_objective;
            if (reference)
              ImGui::TextDisabled("reference");
            else
              ImGui::Text("%.1e", c.rel_error);
            ImGui::TableNextColumn();
            if (!reference) ImGui::Text("%.1e", c.abs_error);
            ImGui::TableNextColumn();
            ImGui::Text("%.1f", 1e3 * c.seconds);
            ImGui::TableNextColumn();
            if (reference)
              ImGui::TextUnformatted("");
            else if (r->too_small)
              ImGui::TextDisabled("n/a");
            else
              ImGui::TextColored(c.passed ? kOkColor : kErrorColor, c.passed ? "pass" : "FAIL");
          }
          ImGui::EndTable();
        }
      }
    }
  }

  if (ImGui::CollapsingHeader("Files", ImGuiTreeNodeFlags_DefaultOpen)) {
    ImGui::TextDisabled("scene file (or \"default\", \"bar 250x21\")");
    file_row("load", ui.scene_path, "Load", s, [&] {
      const std::string err = app.session.load_file(ui.scene_path);
      ui.message = err.empty() ? "loaded " + ui.scene_path : "cannot load: " + err;
      ui.message_is_error = !err.empty();
    });
    ImGui::TextDisabled("save the current state as a scene");
    file_row("save", ui.save_path, "Save scene", s, [&] {
      const std::string err = app.session.save_scene(ui.save_path);
      ui.message = err.empty() ? "saved " + ui.save_path : err;
      ui.message_is_error = !err.empty();
    });
    ImGui::TextDisabled("the shown state as a result (.json, .vtu, .png, .svg, .pdf)");
    file_row("result", ui.result_path, "Save result", s, [&] {
      const std::string err = app.session.save_result(ui.result_path);
      ui.message = err.empty() ? "saved " + ui.result_path : err;
      ui.message_is_error = !err.empty();
    });
    ImGui::TextDisabled("screenshot (PNG)");
    file_row("shot", ui.screenshot_path, "Save screenshot", s, [&] { ui.screenshot_requested = true; });
    if (!ui.message.empty()) {
      ImGui::PushStyleColor(ImGuiCol_Text, ui.message_is_error ? kErrorColor : kOkColor);
      ImGui::TextWrapped("%s", ui.message.c_str());
      ImGui::PopStyleColor();
    }
  }

  if (ImGui::CollapsingHeader("Help: mouse and keys", ImGuiTreeNodeFlags_DefaultOpen)) help_section();
  ImGui::PopItemWidth();
  ImGui::End();
}

} // namespace

void setup_fonts_and_style(float content_scale, float framebuffer_per_window) {
  ImGuiIO& io = ImGui::GetIO();
  const float cs = content_scale > 0.0f ? content_scale : 1.0f;
  const float ratio = framebuffer_per_window > 0.0f ? framebuffer_per_window : 1.0f;
  io.Fonts->Clear();
  // Latin plus the Greek letters and symbols the panel uses.
  static ImVector<ImWchar> ranges;
  if (ranges.empty()) {
    ImFontGlyphRangesBuilder builder;
    builder.AddRanges(io.Fonts->GetGlyphRangesDefault());
    builder.AddText("\u03A8\u03BC\u03BA\u03BB\u03B8\u0394\u2207\u2016\u00D7\u2212\u00B2\u00B7\u2026\u2192\u21C4");
    builder.BuildRanges(&ranges);
  }
  ImFontConfig config;
  config.OversampleH = 2;
  ImFont* font = nullptr;
  for (const char* path : {"/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf", "/usr/share/fonts/TTF/DejaVuSans.ttf",
                           "/usr/share/fonts/dejavu/DejaVuSans.ttf"}) {
    std::error_code ec;
    if (std::filesystem::exists(path, ec)) {
      font = io.Fonts->AddFontFromFileTTF(path, 15.0f * cs, &config, ranges.Data);
      if (font) break;
    }
  }
  if (!font) {
    ImFontConfig fallback;
    fallback.SizePixels = 13.0f * cs;
    io.Fonts->AddFontDefault(&fallback);
  }
  // Glyphs are rasterized in framebuffer pixels; ImGui lays out in window units.
  io.FontGlobalScale = 1.0f / ratio;
  ImGuiStyle style;
  ImGui::StyleColorsLight(&style);
  style.WindowRounding = 0.0f;
  style.FrameRounding = 3.0f;
  style.ScaleAllSizes(cs / ratio);
  ImGui::GetStyle() = style;
}

void draw_ui(App& app, UiState& ui) {
  draw_overlays(app, ui);
  draw_legend(app, ui);
  draw_status(app, ui);
  draw_panel(app, ui);
}

} // namespace softmanip::viewer
