// softmanip-viewer: one window to simulate (drag the handles; statics or implicit-Euler dynamics
// live) and manipulate (drag the targets; the IK optimizer follows live) a soft 2D neo-Hookean bar.
// GLFW window + OpenGL 3.3 core (libepoxy) + Dear ImGui. The logic lives in app.hpp's pieces
// (session.cpp, view.cpp, benchmark.cpp).

#include "softmanip/actuators/actuator.hpp"
#include "softmanip/core/material_info.hpp"
#include "softmanip/solve/app_solver.hpp"
#include "softmanip/core/memory.hpp"
#include "softmanip/io/writers.hpp"
#include "app.hpp"
#include "benchmark.hpp"
#include "gl_renderer.hpp"
#include "ui.hpp"

#include <epoxy/gl.h>
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>
#include <imgui.h>

#include <CLI/CLI.hpp>

#include <algorithm>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <string>
#include <tuple>
#include <vector>

using namespace softmanip;
using namespace softmanip::viewer;

namespace {

volatile std::sig_atomic_t g_quit_signal = 0;
extern "C" void on_quit_signal(int) { g_quit_signal = 1; }

struct Options {
  std::string scene = "default";
  std::string scene_bar;
  int width = 1280, height = 760;
  int frames = 0;
  bool no_vsync = false;
  int benchmark_frames = 0;
  std::string state_out, screenshot, ready_file;
  std::string result_out; ///< --result-out: the shown state through the library's output table
  std::string mode = "simulate";
  bool dynamics = false;
  double budget_ms = 10.0;
  int msaa = -1; // auto: 4 on a GPU, 0 on a software rasterizer (llvmpipe: 4x costs ~30 ms a frame)
};

/// What the GLFW callbacks reach through the window's user pointer.
struct Context {
  App* app = nullptr;
  bool quit = false;
  /// The cursor position of the last motion event. Not glfwGetCursorPos: under X11 that asks the
  /// server for the pointer's position now, which, when frames are slow and events queue up, is
  /// already further along the drag than the press being handled.
  Vector2d cursor = Vector2d::Zero();
};

Context& context(GLFWwindow* w) { return *static_cast<Context*>(glfwGetWindowUserPointer(w)); }

Vector2d cursor(GLFWwindow* w) { return context(w).cursor; }

// The callbacks are installed before ImGui's backend, which chains to them. Presses over an ImGui
// window belong to ImGui; releases and motion always reach the app so a drag ends cleanly.
void on_mouse_button(GLFWwindow* w, int button, int action, int /*mods*/) {
  MouseButton b;
  if (button == GLFW_MOUSE_BUTTON_LEFT)
    b = MouseButton::left;
  else if (button == GLFW_MOUSE_BUTTON_RIGHT)
    b = MouseButton::right;
  else if (button == GLFW_MOUSE_BUTTON_MIDDLE)
    b = MouseButton::middle;
  else
    return;
  App& app = *context(w).app;
  if (action == GLFW_PRESS) {
    if (ImGui::GetIO().WantCaptureMouse) return;
    app.view.mouse_down(b, cursor(w));
  } else if (action == GLFW_RELEASE) {
    app.view.mouse_up(b, cursor(w));
  }
}

void on_cursor(GLFWwindow* w, double x, double y) {
  context(w).cursor = {x, y};
  context(w).app->view.mouse_move({x, y});
}

void on_scroll(GLFWwindow* w, double /*dx*/, double dy) {
  if (ImGui::GetIO().WantCaptureMouse) return;
  context(w).app->view.zoom(dy, cursor(w));
}

void on_key(GLFWwindow* w, int key, int /*scancode*/, int action, int mods) {
  if (action != GLFW_PRESS) return;
  if (ImGui::GetIO().WantTextInput) return; // typing in a text field
  if (key == GLFW_KEY_ESCAPE) {
    context(w).quit = true;
    return;
  }
  if (mods & (GLFW_MOD_CONTROL | GLFW_MOD_ALT | GLFW_MOD_SUPER)) return;
  char c = 0;
  if (key == GLFW_KEY_SPACE)
    c = ' ';
  else if (key >= GLFW_KEY_A && key <= GLFW_KEY_Z)
    c = static_cast<char>('a' + (key - GLFW_KEY_A));
  if (c) apply_shortcut(*context(w).app, c);
}

void on_glfw_error(int code, const char* description) {
  std::fprintf(stderr, "softmanip-viewer: GLFW error %d: %s\n", code, description);
}

bool write_text_file(const std::string& path, const std::string& text) {
  try {
    io::AtomicFile out(path); // the library's atomic write: nothing half-written on failure
    out.write(text);
    out.commit();
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

Geometry query_geometry(GLFWwindow* window) {
  int ww = 0, wh = 0, fw = 0, fh = 0;
  float xs = 1.0f, ys = 1.0f;
  glfwGetWindowSize(window, &ww, &wh);
  glfwGetFramebufferSize(window, &fw, &fh);
  glfwGetWindowContentScale(window, &xs, &ys);
  Geometry g;
  g.window_size = {static_cast<double>(ww), static_cast<double>(wh)};
  g.framebuffer_size = {static_cast<double>(fw), static_cast<double>(fh)};
  g.content_scale = {static_cast<double>(xs), static_cast<double>(ys)};
  return g;
}

} // namespace

int main(int argc, char** argv) {
  softmanip::keep_freed_memory(); // a solve per frame: no page faults for recurring buffers
  softmanip::use_application_solver_settings(1); // BLAS at 1 thread, CHOLMOD's regions serial (app_solver.hpp)
  Options o;
  std::string kinds; // the registered actuator kinds, from their table
  for (const softmanip::ActuatorKind* kind : softmanip::actuator_kinds())
    kinds += std::string(kinds.empty() ? "" : ", ") + kind->json_key;
  CLI::App cli{"softmanip-viewer: simulate and manipulate any softmanip scene (docs/scene-format.md): a soft 2D\n"
               "body of hyperelastic materials (" + softmanip::material_model_names() + ") from a bar, an outline or a\n"
               "mesh, held by handles (movable or fixed clamps) and pins, under gravity and loads, driven by\n"
               "actuators (" + kinds + ").\n"
               "Simulate mode (statics, or dynamics with --dynamics): drag handle centers (translate) and arrow\n"
               "tips (rotate), set the actuators' controls in the panel. Space switches to\n"
               "manipulate mode: drag the red targets and the optimizer moves the handles and actuators within\n"
               "their bounds (inverse kinematics). Escape or closing the window quits (writing --state-out /\n"
               "--screenshot first)."};
  cli.add_option("scene", o.scene, "scene file (JSON, docs/scene-format.md) or 'default'")->capture_default_str();
  cli.add_option("--scene-bar", o.scene_bar,
                 "instead of a scene file: the default scene on a COLSxROWS bar (e.g. 250x21)");
  cli.add_option("--width", o.width, "window width in logical pixels (scaled by the content scale)")
      ->check(CLI::Range(200, 10000))
      ->capture_default_str();
  cli.add_option("--height", o.height, "window height in logical pixels")
      ->check(CLI::Range(150, 10000))
      ->capture_default_str();
  cli.add_option("--mode", o.mode, "start mode")
      ->check(CLI::IsMember({"simulate", "manipulate"}))
      ->capture_default_str();
  cli.add_flag("--dynamics", o.dynamics, "start with implicit-Euler dynamics (instead of statics)");
  cli.add_option("--frames", o.frames, "run N frames, then exit")->check(CLI::NonNegativeNumber);
  cli.add_flag("--no-vsync", o.no_vsync, "do not wait for the display's refresh");
  cli.add_option("--benchmark-frames", o.benchmark_frames,
                 "benchmark: run N frames with vsync off and a scripted drag, print frame-time statistics, exit")
      ->check(CLI::NonNegativeNumber);
  cli.add_option("--budget-ms", o.budget_ms, "time budget per frame for IK iterations and dynamics substeps")
      ->check(CLI::Range(0.1, 10000.0))
      ->capture_default_str();
  cli.add_option("--msaa", o.msaa,
                 "multisample anti-aliasing samples (0: off; default: 4 on a GPU, 0 on a software renderer)")
      ->check(CLI::Range(0, 16));
  cli.add_option("--state-out", o.state_out,
                 "on exit, write the state as JSON (control, positions, targets, mode, "
                 "handle angles, window coordinates of handles and targets)");
  cli.add_option("--screenshot", o.screenshot, "on exit, save a PNG of the last frame");
  cli.add_option("--result-out", o.result_out,
                 "on exit, write the shown state as a result, the format by its extension (.json: the IK "
                 "result record in manipulate mode, else the equilibrium; .vtu; .png, .svg or .pdf drawn by Cairo)");
  cli.add_option("--ready-file", o.ready_file, "after the third frame, write the state JSON here (for GUI tests)");
  CLI11_PARSE(cli, argc, argv);

  // Output paths are checked before any window opens, as the command-line tool does: a missing
  // folder fails now with status 2, not after the session when the file is written.
  for (const auto& [option, path, ext] : {std::tuple<const char*, std::string, const char*>{"--screenshot", o.screenshot, ".png"},
                                          {"--state-out", o.state_out, ".json"},
                                          {"--ready-file", o.ready_file, ""}}) {
    if (path.empty()) continue;
    if (const std::string err = check_output_path(path, ext); !err.empty()) {
      std::cerr << "softmanip-viewer: " << option << ": " << err << "\n";
      return 2;
    }
  }
  if (!o.result_out.empty()) {
    std::string err = check_output_path(o.result_out, "");
    const io::OutputFormat* format = io::find_output_format(o.result_out);
    if (err.empty() && (format == nullptr || !format->writes(io::equilibrium)))
      err = "unsupported extension \"" + io::extension_of(o.result_out) + "\" of \"" + o.result_out + "\" (expected " +
            io::extensions_text(io::output_formats_for(io::equilibrium)) + ")";
    if (!err.empty()) {
      std::cerr << "softmanip-viewer: --result-out: " << err << "\n";
      return 2;
    }
  }

  Scene scene;
  std::string name;
  try {
    if (!o.scene_bar.empty()) {
      scene = parse_bar_scene(o.scene_bar);
      name = "bar " + o.scene_bar;
    } else {
      scene = load_scene(o.scene);
      name = o.scene;
    }
  } catch (const std::exception& e) {
    std::cerr << "softmanip-viewer: " << e.what() << "\n";
    return 2;
  }
  Mode mode = Mode::simulate;
  from_string(o.mode, mode);
  const bool benchmark = o.benchmark_frames > 0;

  glfwSetErrorCallback(on_glfw_error);
  if (!glfwInit()) {
    std::cerr << "softmanip-viewer: cannot initialize GLFW (no display? set DISPLAY, or run under Xvfb)\n";
    return 1;
  }
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
  glfwWindowHint(GLFW_SCALE_TO_MONITOR, GLFW_TRUE); // --width/--height are logical pixels
  const std::string title = "softmanip-viewer - " + name;
  auto create = [&](int samples) {
    glfwWindowHint(GLFW_SAMPLES, samples);
    GLFWwindow* w = glfwCreateWindow(o.width, o.height, title.c_str(), nullptr, nullptr);
    if (!w && samples > 0) {
      glfwWindowHint(GLFW_SAMPLES, 0);
      w = glfwCreateWindow(o.width, o.height, title.c_str(), nullptr, nullptr);
    }
    return w;
  };
  GLFWwindow* window = create(o.msaa < 0 ? 4 : o.msaa);
  if (window && o.msaa < 0) {
    // Multisampling on a software rasterizer costs more than everything else in a frame.
    glfwMakeContextCurrent(window);
    const char* renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
    const std::string r = renderer ? renderer : "";
    if (r.find("llvmpipe") != std::string::npos || r.find("softpipe") != std::string::npos ||
        r.find("Software") != std::string::npos) {
      glfwMakeContextCurrent(nullptr);
      glfwDestroyWindow(window);
      window = create(0);
    }
  }
  if (!window) {
    std::cerr << "softmanip-viewer: cannot create an OpenGL 3.3 core window\n";
    glfwTerminate();
    return 1;
  }
  glfwMakeContextCurrent(window);
  glfwSwapInterval(o.no_vsync || benchmark ? 0 : 1);
  if (epoxy_gl_version() < 33) {
    std::cerr << "softmanip-viewer: OpenGL 3.3 is required, got " << epoxy_gl_version() / 10.0 << "\n";
    glfwDestroyWindow(window);
    glfwTerminate();
    return 1;
  }

  int exit_code = 0;
  {
    App app(std::move(scene), name);
    BenchmarkDriver& bench = app.benchmark; // --benchmark-frames: the scripted interaction
    app.session.set_mode(mode);
    app.session.set_dynamics(o.dynamics);
    app.session.set_frame_budget(1e-3 * o.budget_ms);
    UiState& ui = app.ui;
    ui.scene_path = name; // "bar 250x21" for --scene-bar: Load reads that name back (load_named_scene)
    Context ctx{&app};
    glfwGetCursorPos(window, &ctx.cursor.x(), &ctx.cursor.y());
    glfwSetWindowUserPointer(window, &ctx);
    glfwSetMouseButtonCallback(window, on_mouse_button);
    glfwSetCursorPosCallback(window, on_cursor);
    glfwSetScrollCallback(window, on_scroll);
    glfwSetKeyCallback(window, on_key);
    std::signal(SIGINT, on_quit_signal);
    std::signal(SIGTERM, on_quit_signal);

    IMGUI_CHECKVERSION();
    ImGui::CreateContext();
    ImGui::GetIO().IniFilename = nullptr; // deterministic layout, no imgui.ini next to the user's files
    ImGui_ImplGlfw_InitForOpenGL(window, true);
    ImGui_ImplOpenGL3_Init("#version 330 core");

    {
      GlRenderer renderer;
      if (const std::string err = renderer.init(); !err.empty()) {
        std::cerr << "softmanip-viewer: " << err << "\n";
        exit_code = 1;
      }
      float font_scale = 0.0f, font_ratio = 0.0f;
      bool fonts_uploaded = false;
      std::vector<FrameSample> samples;
      const bool settle_phase = benchmark && app.session.mode() == Mode::manipulate;
      if (settle_phase) bench.prepare_path(o.benchmark_frames); // before the clock runs
      int settled_after = -1; // settle-phase frames until the optimizer settled
      double previous = glfwGetTime();
      Geometry g;
      for (int frame = 0; exit_code == 0; ++frame) {
        glfwPollEvents();
        if (g_quit_signal) glfwSetWindowShouldClose(window, GLFW_TRUE);
        const bool last = glfwWindowShouldClose(window) || ctx.quit || ui.quit_requested ||
                          (o.frames > 0 && frame + 1 >= o.frames) ||
                          (benchmark && !settle_phase && frame + 1 >= o.benchmark_frames) ||
                          (settle_phase && (settled_after >= 0 || frame + 1 >= o.benchmark_frames + kSettleFrames));
        const double now = glfwGetTime();
        const double dt = frame == 0 ? 1.0 / 60.0 : now - previous;
        previous = now;
        if (frame > 0) {
          samples.back().frame = dt;
          ui.frame_ms = frame == 1 ? 1e3 * dt : 0.9 * ui.frame_ms + 0.1 * 1e3 * dt;
        }

        g = query_geometry(window);
        app.view.set_geometry(g);
        const float ratio = static_cast<float>(g.framebuffer_per_window().x());
        if (static_cast<float>(g.content_scale.x()) != font_scale || ratio != font_ratio) {
          font_scale = static_cast<float>(g.content_scale.x());
          font_ratio = ratio;
          setup_fonts_and_style(font_scale, font_ratio);
          if (fonts_uploaded) { // the backend uploads the atlas by itself on its first frame only
            ImGui_ImplOpenGL3_DestroyFontsTexture();
            ImGui_ImplOpenGL3_CreateFontsTexture();
          }
        }
        ImGui_ImplOpenGL3_NewFrame();
        ImGui_ImplGlfw_NewFrame();
        ImGui::NewFrame();
        fonts_uploaded = true;

        if (benchmark) bench.drive(frame, o.benchmark_frames);
        app.session.update(std::min(dt, 0.1));
        if (settle_phase && frame >= o.benchmark_frames && settled_after < 0 && app.session.ik_settled())
          settled_after = frame - o.benchmark_frames + 1;
        FrameSample sample;
        sample.solver = app.session.solver_seconds();
        sample.newton = app.session.status().frame_iterations;
        sample.live = app.session.live_frame();
        if (app.session.mode() == Mode::manipulate) {
          const std::vector<Vector2d> fp = app.session.feature_positions();
          for (std::size_t f = 0; f < fp.size() && f < app.session.targets().size(); ++f)
            sample.error = std::max(sample.error, (fp[f] - app.session.targets()[f]).norm());
        }
        double t = glfwGetTime();
        ui.solver_ms = frame == 0 ? 1e3 * app.session.solver_seconds() : 0.9 * ui.solver_ms + 0.1 * 1e3 * app.session.solver_seconds();

        draw_ui(app, ui);
        ImGui::Render();
        sample.ui = glfwGetTime() - t;
        t = glfwGetTime();
        const int fw = static_cast<int>(g.framebuffer_size.x()), fh = static_cast<int>(g.framebuffer_size.y());
        if (fw > 0 && fh > 0) {
          glViewport(0, 0, fw, fh);
          glClearColor(1.0f, 1.0f, 1.0f, 1.0f);
          glClear(GL_COLOR_BUFFER_BIT);
          renderer.draw(app, ui.mesh);
          ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
          sample.draw = glfwGetTime() - t;
          if (ui.screenshot_requested) {
            const std::string err = save_framebuffer_png(fw, fh, ui.screenshot_path);
            ui.message = err.empty() ? "saved " + ui.screenshot_path : err;
            ui.message_is_error = !err.empty();
            ui.screenshot_requested = false;
          }
          if (last && !o.screenshot.empty()) {
            if (const std::string err = save_framebuffer_png(fw, fh, o.screenshot); !err.empty()) {
              std::cerr << "softmanip-viewer: --screenshot: " << err << "\n";
              exit_code = 1;
            }
          }
        }
        t = glfwGetTime();
        glfwSwapBuffers(window);
        sample.swap = glfwGetTime() - t;
        samples.push_back(sample);
        if (frame == 2 && !o.ready_file.empty() && !write_text_file(o.ready_file, state_json(app.session, app.view).dump(2) + "\n"))
          std::cerr << "softmanip-viewer: cannot write --ready-file " << o.ready_file << "\n";
        if (last) break;
      }
      if (benchmark) {
        GLint msaa_samples = 0;
        glGetIntegerv(GL_SAMPLES, &msaa_samples);
        const char* r = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
        const std::string gl = std::string("GL renderer ") + (r ? r : "?") + ", " + std::to_string(msaa_samples) + "x MSAA";
        print_benchmark(app.session, gl, g, std::move(samples), o.benchmark_frames, settled_after);
      }
    }
    if (!o.result_out.empty())
      if (const std::string err = app.session.save_result(o.result_out); !err.empty()) {
        std::cerr << "softmanip-viewer: --result-out: " << err << "\n";
        exit_code = 1;
      }
    if (!o.state_out.empty() && !write_text_file(o.state_out, state_json(app.session, app.view).dump(2) + "\n")) {
      std::cerr << "softmanip-viewer: cannot write --state-out " << o.state_out << "\n";
      exit_code = 1;
    }

    ImGui_ImplOpenGL3_Shutdown();
    ImGui_ImplGlfw_Shutdown();
    ImGui::DestroyContext();
  }
  glfwDestroyWindow(window);
  glfwTerminate();
  return exit_code;
}
