#pragma once
/// @file app.hpp
/// The viewer as its pieces: the Session (session.hpp: scene, model, stepping, background
/// checks, saves), the View of it (view.hpp: transform, picking, dragging), the panel's UiState
/// (ui_state.hpp) and the benchmark driver (benchmark.hpp). App only holds and wires them; the
/// callers (main.cpp, ui.cpp, the tests) use app.session, app.view, app.ui and app.benchmark
/// directly. Free of GL, GLFW and ImGui like its pieces.

#include "benchmark.hpp"
#include "session.hpp"
#include "ui_state.hpp"
#include "view.hpp"

#include <nlohmann/json.hpp>

#include <string>

namespace softmanip::viewer {

struct App {
  /// Loads `scene` (a validated Scene); `name` is shown and written to the state dump.
  explicit App(Scene scene, std::string name = "default") : session(std::move(scene), std::move(name)) {}

  Session session;           // declared first: the View and the driver refer to it
  View view{session};        // observes the session (refits on load, drops drags on reset)
  UiState ui;
  BenchmarkDriver benchmark{session}; // --benchmark-frames: the scripted interaction
};

/// Everything a test or a script needs: mode, control, handle angles, positions, targets, feature
/// errors, window coordinates of handle centers / arrow tips / targets (through `view`), cable
/// tensions and cavity pressures (with their ranges), view, content scale.
nlohmann::ordered_json state_json(const Session& session, const View& view);

/// The keyboard shortcuts (the course apps' keys):
///   Space  simulate ⇄ manipulate        d  dynamics (implicit Euler) on/off
///   g      gravity on/off                s  slow motion on/off (dynamics)
///   r      reset                         p  run / pause
///   n      single step (while paused)    f  fit the view
/// Returns true if `key` (lower-case ASCII or ' ') is one of them. Escape (quit) is main.cpp's.
bool apply_shortcut(App& app, char key);
struct ShortcutHelp {
  const char* key;
  const char* action;
};
extern const ShortcutHelp kShortcuts[8];

} // namespace softmanip::viewer
