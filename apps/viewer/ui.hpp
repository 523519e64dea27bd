#pragma once
/// @file ui.hpp
/// The Dear ImGui side of the viewer: fonts and style scaled by the content scale, the control
/// panel, the energy legend, the status line, and the scene overlays (pins, handles as arrows,
/// features, targets) drawn into ImGui's background draw list in window coordinates.

#include "app.hpp"
#include "gl_renderer.hpp"

#include <string>

namespace softmanip::viewer {

/// (Re)builds the font atlas and the style for a content scale and framebuffer/window ratio:
/// fonts are rasterized at content_scale × their size in framebuffer pixels and displayed at
/// 1 / ratio, so text has the same physical size on Retina (ratio 2) and on a 2× X11 desktop
/// (ratio 1). Call before ImGui_ImplOpenGL3_NewFrame (which uploads the atlas if needed).
void setup_fonts_and_style(float content_scale, float framebuffer_per_window);

/// Builds this frame's panel, legend, status line and overlays. Actions change `app` directly;
/// screenshot and quit requests are left in `ui` for main.cpp.
void draw_ui(App& app, UiState& ui);

} // namespace softmanip::viewer
