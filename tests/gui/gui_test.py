#!/usr/bin/env python3
"""GUI tests of softmanip-viewer: the real program in a real window under its own Xvfb, driven
with xdotool the way a person drives it (mouse move, press, several moves, release; Escape).
Python standard library only.

    gui_test.py --viewer PATH --png-stats PATH [--work-dir DIR] CASE

CASE:
  translate   drag the right handle's center by a known pixel offset: the handle's translation
              in the --state-out dump is the offset in world units, the right end nodes follow
  rotate      drag the right handle's arrow tip along an arc: its angle changes by the arc's angle
  manipulate  in manipulate mode drag a target: the optimizer brings the feature onto it
  screenshot  --screenshot writes a PNG that shows the mesh (not a blank frame)
  legend      at 800 x 500 the legend (color bar, cable, cavity, fixed handle) fits above the
              status line: each swatch's color is found in the legend's strip of the screenshot
  hidpi       the translate drag at 2x content scale (Xft.dpi: 192): content_scale is 2 and the
              same handle is picked and moved

Each case starts Xvfb on a free display (-displayfd), sets LIBGL_ALWAYS_SOFTWARE=1 (Mesa llvmpipe),
starts the viewer with --ready-file (the state JSON after the third frame: window coordinates of
handle centers, arrow tips and targets, from the deterministic fit-to-view at start), drags, then
presses Escape, which makes the viewer write --state-out and exit.
"""

import argparse
import json
import math
import os
import select
import shutil
import subprocess
import sys
import time

TIMEOUT = 30.0  # seconds for any one wait


class Failure(Exception):
    pass


def check(condition, message):
    if not condition:
        raise Failure(message)


class Display:
    """Xvfb on a display it picks itself (-displayfd), optionally with an Xft.dpi resource."""

    def __init__(self, screen="1280x800x24", dpi=None):
        self.screen, self.dpi = screen, dpi

    def __enter__(self):
        for tool in ("Xvfb", "xdotool") + (("xrdb",) if self.dpi else ()):
            check(shutil.which(tool), f"{tool} is not installed (scripts/setup.sh installs it)")
        read_fd, write_fd = os.pipe()
        self.proc = subprocess.Popen(
            ["Xvfb", "-displayfd", str(write_fd), "-screen", "0", self.screen, "-nolisten", "tcp", "-noreset"],
            pass_fds=(write_fd,), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        os.close(write_fd)
        number = b""
        deadline = time.monotonic() + TIMEOUT
        while not number.endswith(b"\n"):
            ready, _, _ = select.select([read_fd], [], [], max(0.0, deadline - time.monotonic()))
            if not ready:
                break
            chunk = os.read(read_fd, 64)
            if not chunk:
                break
            number += chunk
        os.close(read_fd)
        check(number.strip().isdigit(), "Xvfb did not start")
        self.name = ":" + number.strip().decode()
        self.env = dict(os.environ, DISPLAY=self.name, LIBGL_ALWAYS_SOFTWARE="1")
        self.env.pop("WAYLAND_DISPLAY", None)
        if self.dpi:
            subprocess.run(["xrdb", "-nocpp", "-merge"], input=f"Xft.dpi: {self.dpi}\n", text=True, env=self.env,
                           check=True, timeout=TIMEOUT)
        return self

    def __exit__(self, *exc):
        self.proc.terminate()
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()

    def xdotool(self, *args):
        out = subprocess.run(["xdotool", *map(str, args)], env=self.env, check=True, timeout=TIMEOUT,
                             capture_output=True, text=True)
        return out.stdout


class Viewer:
    def __init__(self, display, viewer, work_dir, args):
        self.display = display
        self.ready_path = os.path.join(work_dir, "ready.json")
        self.state_path = os.path.join(work_dir, "state.json")
        for p in (self.ready_path, self.state_path):
            if os.path.exists(p):
                os.remove(p)
        self.log = open(os.path.join(work_dir, "viewer.log"), "w")
        cmd = [viewer, "--ready-file", self.ready_path, "--state-out", self.state_path, *map(str, args)]
        print("$", " ".join(cmd), flush=True)
        self.proc = subprocess.Popen(cmd, env=display.env, stdout=self.log, stderr=subprocess.STDOUT)

    def wait_ready(self):
        deadline = time.monotonic() + TIMEOUT
        while not os.path.exists(self.ready_path):
            check(self.proc.poll() is None, f"the viewer exited early with status {self.proc.returncode}")
            check(time.monotonic() < deadline, "the viewer did not come up")
            time.sleep(0.05)
        with open(self.ready_path) as f:
            ready = json.load(f)
        ids = self.display.xdotool("search", "--name", "softmanip-viewer").split()
        check(ids, "no softmanip-viewer window")
        self.window = ids[0]
        return ready

    def move(self, p):
        self.display.xdotool("mousemove", "--window", self.window, round(p[0]), round(p[1]))

    def drag(self, points, pause=0.04):
        """Left-button drag through `points` (window coordinates, integers)."""
        self.move(points[0])
        time.sleep(0.3)  # a few frames: ImGui sees the cursor over the scene, not over a panel
        self.display.xdotool("mousedown", "1")
        time.sleep(0.1)
        for p in points[1:]:
            self.move(p)
            time.sleep(pause)
        time.sleep(0.1)
        self.display.xdotool("mouseup", "1")

    def quit(self):
        """Escape, then the state the viewer wrote on exit."""
        self.display.xdotool("key", "Escape")
        return self.finish("on Escape")

    def finish(self, why):
        """Waits for the viewer to exit (`why`: what should make it), checks its status and returns
        the state it wrote on exit."""
        try:
            self.proc.wait(timeout=TIMEOUT)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            raise Failure(f"the viewer did not exit {why}")
        self.log.close()
        check(self.proc.returncode == 0, f"the viewer exited with status {self.proc.returncode}")
        with open(self.state_path) as f:
            return json.load(f)


def dist(a, b):
    return math.hypot(a[0] - b[0], a[1] - b[1])


def run_translate(args, dpi=None, screen="1280x800x24", scale=1):
    with Display(screen, dpi) as d:
        v = Viewer(d, args.viewer, args.work_dir, ["--width", 1240, "--height", 760])
        ready = v.wait_ready()
        cs = ready["content_scale"]
        print(f"content_scale {cs}, window {ready['window_size']}, framebuffer {ready['framebuffer_size']}")
        check(cs == [scale, scale], f"content_scale is {cs}, expected [{scale}, {scale}]")
        check(ready["window_size"] == [1240 * scale, 760 * scale], f"window size {ready['window_size']}")
        right = len(ready["handles"]) - 1
        h0 = ready["handles"][right]
        ppu = ready["view"]["window_pixels_per_unit"]
        start = (round(h0["center_window"][0]), round(h0["center_window"][1]))
        dx, dy = -70 * scale, -90 * scale  # window pixels (y down): left and up
        points = [(start[0] + round(dx * k / 8), start[1] + round(dy * k / 8)) for k in range(9)]
        v.drag(points)
        time.sleep(0.6)  # let the solves finish
        final = v.quit()
    h1 = final["handles"][right]
    expected = (h0["translation"][0] + dx / ppu, h0["translation"][1] - dy / ppu)
    tol = 1.5 / ppu  # a pixel and a half
    got = h1["translation"]
    print(f"translation {got}, expected {expected} (tolerance {tol:.2e}; {ppu:.1f} px per unit)")
    check(dist(got, expected) < tol, "the right handle did not move by the dragged offset")
    check(abs(h1["angle"] - h0["angle"]) < 1e-12, "the right handle rotated")
    for k, h in enumerate(final["handles"][:right]):
        check(h["translation"] == ready["handles"][k]["translation"], f"handle {k} moved")
    check(final["solve"]["ok"], f"the solve failed: {final['solve']}")
    # The bar deformed: the right end nodes moved with the handle, the middle moved some.
    delta = (got[0] - h0["translation"][0], got[1] - h0["translation"][1])
    for n in h1["nodes"]:
        p0, p1 = ready["positions"][n], final["positions"][n]
        moved = (p1[0] - p0[0], p1[1] - p0[1])
        check(dist(moved, delta) < 1e-3, f"node {n} moved by {moved}, expected {delta}")
    mid = len(final["positions"]) // 2
    shift = dist(final["positions"][mid], ready["positions"][mid])
    print(f"middle node {mid} moved by {shift:.4f}")
    check(shift > 0.05 * math.hypot(*delta), "the bar did not deform")


def run_rotate(args):
    with Display() as d:
        v = Viewer(d, args.viewer, args.work_dir, ["--width", 1240, "--height", 760])
        ready = v.wait_ready()
        right = len(ready["handles"]) - 1
        h0 = ready["handles"][right]
        c, tip = h0["center_window"], h0["tip_window"]
        r = dist(c, tip)
        phi0 = math.atan2(-(tip[1] - c[1]), tip[0] - c[0])  # world orientation (y up)
        turn = math.radians(-40.0)
        points = [(round(c[0] + r * math.cos(phi0 + turn * k / 10)), round(c[1] - r * math.sin(phi0 + turn * k / 10)))
                  for k in range(11)]
        v.drag(points)
        time.sleep(0.6)
        final = v.quit()
    h1 = final["handles"][right]

    def angle(p):
        return math.atan2(-(p[1] - c[1]), p[0] - c[0])

    expected = h0["angle"] + (angle(points[-1]) - angle(points[0]))
    print(f"angle {h1['angle']:.5f}, expected {expected:.5f} (the arc: {math.degrees(turn):.1f} degrees)")
    check(abs(h1["angle"] - expected) < 2e-3, "the right handle did not rotate by the dragged arc")
    check(dist(h1["translation"], h0["translation"]) < 1e-12, "the right handle was translated")
    check(final["solve"]["ok"], f"the solve failed: {final['solve']}")
    # The right end nodes turned about the handle center.
    cw = h0["center"]
    for n in h1["nodes"]:
        p = final["positions"][n]
        a0 = math.atan2(ready["rest_positions"][n][1] - cw[1], ready["rest_positions"][n][0] - cw[0])
        a1 = math.atan2(p[1] - cw[1], p[0] - cw[0])
        if dist(ready["rest_positions"][n], cw) > 1e-9:
            d_angle = math.remainder(a1 - a0 - (h1["angle"] - h0["angle"]), 2 * math.pi)
            check(abs(d_angle) < 1e-2, f"node {n} did not turn with the handle")


def run_manipulate(args):
    with Display() as d:
        v = Viewer(d, args.viewer, args.work_dir, ["--width", 1240, "--height", 760, "--mode", "manipulate"])
        ready = v.wait_ready()
        check(ready["mode"] == "manipulate", "not in manipulate mode")
        ppu = ready["view"]["window_pixels_per_unit"]
        t0 = ready["targets_window"][0]
        start = (round(t0[0]), round(t0[1]))
        dy = -50
        points = [(start[0], start[1] + round(dy * k / 8)) for k in range(9)]
        v.drag(points)
        time.sleep(1.5)  # the optimizer converges within a few frames
        final = v.quit()
    expected = (ready["targets"][0][0], ready["targets"][0][1] - dy / ppu)
    got = final["targets"][0]
    print(f"target 0 {got}, expected {expected}; feature errors {final['feature_errors']}; ik {final['ik']}")
    check(dist(got, expected) < 1.5 / ppu, "the target did not follow the drag")
    check(not final["ik"]["error"], f"IK error: {final['ik']['message']}")
    for k, e in enumerate(final["feature_errors"]):
        check(e < 1e-3, f"feature {k} is {e} from its target")
    moved = sum(math.hypot(*h["translation"]) for h in final["handles"])
    check(moved > 1e-4, "the handles did not move")


def png_stats(args, path, rect=None, colors=()):
    """viewer_png_stats on `path` inside rect (x0, y0, x1, y1), counting pixels near `colors` (RRGGBB)."""
    cmd = [args.png_stats, path] + ([str(int(v)) for v in rect] if rect else []) + list(colors)
    return json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True, timeout=TIMEOUT).stdout)


def run_screenshot(args):
    shots = {}
    with Display() as d:
        for mode in ("simulate", "manipulate"):
            path = os.path.join(args.work_dir, f"{mode}.png")
            if os.path.exists(path):
                os.remove(path)
            v = Viewer(d, args.viewer, args.work_dir,
                       ["--width", 1240, "--height", 760, "--mode", mode, "--frames", 12, "--screenshot", path])
            shots[mode] = (path, v.finish("after --frames"))
    for mode, (path, state) in shots.items():
        check(os.path.exists(path), f"no screenshot at {path}")
        ratio = state["framebuffer_size"][0] / state["window_size"][0]
        lo, hi = state["view"]["scene_rect_window"]
        rect = [lo[0] * ratio, lo[1] * ratio, hi[0] * ratio, hi[1] * ratio]
        whole = png_stats(args, path)
        scene = png_stats(args, path, rect)
        panel = png_stats(args, path, [0, 0, lo[0] * ratio, state["framebuffer_size"][1]])
        print(f"{mode}: {path}: whole {whole}; scene area {scene}; panel {panel}")
        check([whole["width"], whole["height"]] == state["framebuffer_size"], "the PNG is not the framebuffer's size")
        # The bar covers ~8% of the scene area at the start view; its triangles are viridis-colored.
        check(scene["viridis"] > 0.03 * scene["pixels"], f"{mode}: the mesh is not in the screenshot")
        check(scene["non_background"] < 0.5 * scene["pixels"], f"{mode}: the scene area is not mostly background")
        check(panel["non_background"] > 0.5 * panel["pixels"], f"{mode}: the panel is not in the screenshot")


# The legend's swatches: the cable and cavity kinds' draw-style colors (src/actuators/cable.cpp,
# cavity.cpp; the cavity's outline) and kFixedHandle (src/render/colormap.hpp).
CABLE, CAVITY, FIXED = "0073B2", "CC78A6", "6B6B6B"


def run_legend(args):
    scene = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scenes", "cable-cavity.json")
    path = os.path.join(args.work_dir, "legend.png")
    if os.path.exists(path):
        os.remove(path)
    with Display() as d:
        v = Viewer(d, args.viewer, args.work_dir, [scene, "--width", 800, "--height", 500, "--frames", 12,
                                                   "--screenshot", path])
        state = v.finish("after --frames")
    check(os.path.exists(path), f"no screenshot at {path}")
    ratio = state["framebuffer_size"][0] / state["window_size"][0]
    lo, hi = state["view"]["scene_rect_window"]
    width = state["framebuffer_size"][0]
    # The legend: right of the scene rectangle, above the status line.
    left, bottom = hi[0] * ratio, hi[1] * ratio
    stats = png_stats(args, path, [left, 0, width, bottom], [CABLE, CAVITY])
    print(f"legend strip x >= {left:.0f}, y < {bottom:.0f} of {path}: {stats}")
    check(stats["viridis"] > 0.02 * stats["pixels"], "the color bar is not in the legend")
    cable, cavity = stats["colors"][CABLE], stats["colors"][CAVITY]
    check(cable[0] >= 15, "the legend's cable row is missing")
    # The cavity swatch (an outlined box one font tall, ~15 px) is whole: not clipped by the bottom.
    check(cavity[0] >= 15 and cavity[2] - cavity[1] >= 13, f"the legend's cavity swatch is cut off: {cavity}")
    check(cavity[2] < bottom - 4 * ratio, f"the cavity swatch touches the legend's bottom: {cavity}")
    # Below it, the last row: the fixed handle's gray clamp and its label.
    below = png_stats(args, path, [left, cavity[2] + 1, width, bottom], [FIXED])
    print(f"below the cavity row: {below}")
    check(below["colors"][FIXED][0] >= 20, "the legend's fixed-handle row is cut off")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--viewer", required=True)
    parser.add_argument("--png-stats", required=True)
    parser.add_argument("--work-dir", default="gui-test")
    parser.add_argument("case", choices=["translate", "rotate", "manipulate", "screenshot", "legend", "hidpi"])
    args = parser.parse_args()
    os.makedirs(args.work_dir, exist_ok=True)
    started = time.monotonic()
    try:
        if args.case == "translate":
            run_translate(args)
        elif args.case == "rotate":
            run_rotate(args)
        elif args.case == "manipulate":
            run_manipulate(args)
        elif args.case == "screenshot":
            run_screenshot(args)
        elif args.case == "legend":
            run_legend(args)
        elif args.case == "hidpi":
            run_translate(args, dpi=192, screen="2560x1600x24", scale=2)
    except (Failure, subprocess.SubprocessError, OSError, KeyError, ValueError) as e:
        print(f"FAIL {args.case}: {e}", flush=True)
        log = os.path.join(args.work_dir, "viewer.log")
        if os.path.exists(log):
            print("viewer output:\n" + open(log).read())
        return 1
    print(f"PASS {args.case} ({time.monotonic() - started:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
