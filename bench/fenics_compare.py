#!/usr/bin/env python3
"""Side-by-side static solve of the same neo-Hookean bar with FEniCSx (DOLFINx + PETSc/MUMPS) and
with softmanip (bench/fenics_driver.cpp).

Both solve the default scene's bar at other resolutions: a 1 x 0.1 bar, the same structured mesh
(node (r, c) at index c*rows + r, each cell cut along the diagonal from (r, c) to (r+1, c+1)),
Psi(F) = mu/2 (|F|^2 - 2) - mu ln J + kappa/2 (ln J)^2 with mu = kappa = 1024, density 1 and gravity
(0, -10), both end columns fixed (DOLFINx: Dirichlet conditions; softmanip: exact pins, or
springs of stiffness K with --pin-stiffness K), Newton from rest until the residual is 1e-8 of the
initial one (softmanip: or its round-off floor, if higher; see bench/fenics_driver.cpp). P1 gravity
loads equal softmanip's lumped ones (the integral of a hat function over a triangle is A/3).

Times are wall clock of the Newton solve alone: DOLFINx's NewtonSolver.solve (assembly, MUMPS
factorization and solve every iteration; form compilation excluded) and softmanip's
solve_statics. "first" is the first solve (includes MUMPS's and CHOLMOD's symbolic analysis and
softmanip's Hessian layout), "best" the minimum over repeated solves from rest.

Usage (after scripts/install-fenics.sh; run with Debian's python, /usr/bin/python3):
  /usr/bin/python3 bench/fenics_compare.py --driver build/bench/softmanip_fenics_driver \
      [--sizes 300x30,1001x101] [--repeats 3] [--json out.json]

--whole-process CLI (the `softmanip` binary) times what a user sees instead: whole processes
`softmanip statics bar.json --output r.json` (from exec to exit: scene parse, mesh, model, layout,
symbolic analysis, solve, result JSON written and synced), on the same bar held the same way
(a scene file {"mesh": {"bar": ...}, "pin_mode": "exact"}: the driver's bar_scene with exact pins)
with the driver's stopping tolerance (--tolerance, printed by the driver), against FEniCSx's Newton
loop alone and against the whole FEniCSx process (python start, imports, mesh, forms from the JIT
cache, Newton), each run as its own process, the two alternated so they share the machine's
load. Wall clock by time.perf_counter around each child process, best and median of --repeats.
It also checks the CLI's displacements against a 1000x tighter solve (max |dx| over the sag).
  /usr/bin/python3 bench/fenics_compare.py --whole-process build/apps/cli/softmanip \
      --driver build/bench/softmanip_fenics_driver [--sizes 300x30,1001x101] [--repeats 5] [--json out.json]
"""

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time


def bar_mesh(columns, rows, length=1.0, height=0.1, origin=(0.0, 0.45)):
    """The same nodes and counter-clockwise triangles as softmanip's make_bar."""
    import numpy as np

    x = np.zeros((columns * rows, 2))
    for c in range(columns):
        for r in range(rows):
            x[c * rows + r] = (origin[0] + length * c / (columns - 1), origin[1] + height * r / (rows - 1))
    cells = []
    for c in range(columns - 1):
        for r in range(rows - 1):
            a, b = c * rows + r, (c + 1) * rows + r  # (r, c), (r, c+1)
            d, e = (c + 1) * rows + r + 1, c * rows + r + 1  # (r+1, c+1), (r+1, c)
            cells.append((a, b, d))
            cells.append((a, d, e))
    return x, np.array(cells, dtype=np.int64)


def solve_dolfinx(columns, rows, repeats, mu=1024.0, kappa=1024.0, rho=1.0, g=(0.0, -10.0)):
    import numpy as np
    import ufl
    from mpi4py import MPI
    from petsc4py import PETSc
    from dolfinx import fem, mesh
    from dolfinx.fem.petsc import NonlinearProblem
    from dolfinx.nls.petsc import NewtonSolver

    x, cells = bar_mesh(columns, rows)
    domain = ufl.Mesh(ufl.VectorElement("Lagrange", ufl.triangle, 1))
    msh = mesh.create_mesh(MPI.COMM_WORLD, cells, x, domain)
    V = fem.VectorFunctionSpace(msh, ("Lagrange", 1))
    u = fem.Function(V)  # displacement; softmanip's x = X + u
    v, du = ufl.TestFunction(V), ufl.TrialFunction(V)
    F = ufl.Identity(2) + ufl.grad(u)
    J = ufl.det(F)
    psi = mu / 2 * (ufl.inner(F, F) - 2) - mu * ufl.ln(J) + kappa / 2 * ufl.ln(J) ** 2
    body = fem.Constant(msh, PETSc.ScalarType((rho * g[0], rho * g[1])))
    Pi = psi * ufl.dx - ufl.dot(body, u) * ufl.dx
    residual = ufl.derivative(Pi, u, v)
    jacobian = ufl.derivative(residual, u, du)
    x0, x1 = x[:, 0].min(), x[:, 0].max()
    ends = fem.locate_dofs_geometrical(V, lambda p: np.isclose(p[0], x0) | np.isclose(p[0], x1))
    zero = np.zeros(2, dtype=PETSc.ScalarType)
    bc = fem.dirichletbc(zero, ends, V)
    problem = NonlinearProblem(residual, u, bcs=[bc], J=jacobian)
    solver = NewtonSolver(MPI.COMM_WORLD, problem)
    # The stopping test is absolute: ||F(u)|| <= 1e-8 ||F(0)||. DOLFINx's own relative test divides by
    # the norm of the first Newton correction, not by the initial residual (NewtonSolver sets
    # residual0 from dx at iteration 1): with rtol = 1e-8 it stops at 3.3e-6 of the initial residual
    # on the 1001 x 101 bar after 3 iterations, a looser solve than the one asked for.
    from dolfinx.fem.petsc import create_vector

    residual_vector = create_vector(problem.L)

    def residual_norm():
        problem.F(u.vector, residual_vector)
        return residual_vector.norm()

    u.x.array[:] = 0.0
    initial = residual_norm()
    solver.convergence_criterion = "residual"
    solver.rtol = 1e-300
    solver.atol = 1e-8 * initial
    solver.max_it = 50
    ksp = solver.krylov_solver
    opts = PETSc.Options()
    prefix = ksp.getOptionsPrefix()
    opts[f"{prefix}ksp_type"] = "preonly"
    opts[f"{prefix}pc_type"] = "lu"
    opts[f"{prefix}pc_factor_mat_solver_type"] = "mumps"
    ksp.setFromOptions()
    times, iterations = [], 0
    for _ in range(repeats):
        u.x.array[:] = 0.0
        t0 = time.perf_counter()
        iterations, converged = solver.solve(u)
        times.append(time.perf_counter() - t0)
        if not converged:
            raise RuntimeError("DOLFINx Newton did not converge")
    return {"triangles": len(cells), "dofs": V.dofmap.index_map.size_global * 2, "iterations": int(iterations),
            "first_ms": 1e3 * times[0], "best_ms": 1e3 * min(times[1:] or times),
            "residual_reduction": residual_norm() / initial}


def solve_softmanip(driver, columns, rows, repeats, extra):
    out = subprocess.run([driver, str(columns), str(rows), str(repeats)] + extra, check=True, capture_output=True,
                         text=True).stdout
    return json.loads(out)


def timed_run(command, cwd=None):
    """(seconds of wall clock from fork to exit, stdout, stderr) of one child process."""
    t0 = time.perf_counter()
    p = subprocess.run(command, cwd=cwd, capture_output=True, text=True)
    seconds = time.perf_counter() - t0
    if p.returncode != 0:
        raise RuntimeError(f"{command[0]} failed ({p.returncode}): {p.stderr.strip()}")
    return seconds, p.stdout, p.stderr


def cli_timings(stderr):
    """{phase: ms} from the lines of `softmanip statics --timings`."""
    phases = {}
    for line in stderr.splitlines():
        if line.startswith("softmanip: timing: "):
            name, ms = line[len("softmanip: timing: "):].rsplit(None, 2)[0:2]
            phases[name.strip()] = float(ms)
    return phases


def positions(path):
    import numpy as np

    with open(path) as f:
        return np.array(json.load(f)["positions"], dtype=float)


def whole_process(a):
    """The --whole-process comparison (see the module's docstring)."""
    import numpy as np

    rows_out = []
    work = tempfile.mkdtemp(prefix="fenics_compare_")
    print("| bar | triangles | FEniCSx Newton first / best [ms] | FEniCSx whole process best / median [ms] | "
          "softmanip whole process best / median [ms] | its solve (first, cold) [ms] | ratio: FEniCSx Newton first "
          "/ softmanip whole (best) | ratio: FEniCSx Newton best / softmanip whole (best) | max dx / sag |")
    print("|---|---|---|---|---|---|---|---|---|")
    try:
        for size in a.sizes.split(","):
            columns, rows = (int(v) for v in size.split("x"))
            driver = solve_softmanip(a.driver, columns, rows, 1, [])
            tolerance = driver["tolerance"]
            scene = os.path.join(work, f"bar{columns}x{rows}.json")
            with open(scene, "w") as f:
                json.dump({"mesh": {"bar": {"columns": columns, "rows": rows}}, "pin_mode": "exact"}, f)
            cli = [a.whole_process, "statics", scene, "--output", os.path.join(work, "r.json"),
                   "--tolerance", repr(tolerance), "--timings"]
            fenics = [sys.executable, os.path.abspath(__file__), "--fenics-only", size]
            timed_run(fenics)  # fills the JIT cache for this bar's forms (not timed)
            # FEniCSx's Newton loop warm (repeated solves in one process: MUMPS's analysis redone, forms
            # compiled) for the "best"; the "first" is each child process's one solve.
            fx_newton_best = [solve_dolfinx(columns, rows, a.repeats + 1)["best_ms"]]
            cli_s, fx_s, fx_newton_first, phases = [], [], [], []
            for _ in range(a.repeats):  # alternated: both see the same load
                seconds, out, _ = timed_run(fenics)
                fx = json.loads(out)
                fx_s.append(seconds)
                fx_newton_first.append(fx["first_ms"])
                seconds, out, err = timed_run(cli)
                cli_s.append(seconds)
                phases.append(cli_timings(err))
                iterations = int(out.split("after ")[1].split()[0])
                if iterations != driver["iterations"]:
                    raise RuntimeError(f"CLI took {iterations} Newton iterations, the driver {driver['iterations']}")
            # Accuracy: against a solve 1000x tighter (at its round-off floor if that is higher).
            x = positions(os.path.join(work, "r.json"))
            tight = os.path.join(work, "tight.json")
            timed_run([a.whole_process, "statics", scene, "--output", tight, "--tolerance", repr(tolerance * 1e-3)])
            xt = positions(tight)
            rest_y = 0.45 + 0.1 * (np.arange(len(x)) % rows) / (rows - 1)
            sag = float(np.max(rest_y - xt[:, 1]))
            error = float(np.max(np.abs(x - xt))) / sag
            best = min(cli_s)
            solve_key = next((k for k in phases[0] if k.startswith("solve")), None)
            solve_ms = statistics.median(p[solve_key] for p in phases) if solve_key else float("nan")
            row = {"columns": columns, "rows": rows, "triangles": driver["triangles"], "tolerance": tolerance,
                   "fenicsx_newton_first_ms": min(fx_newton_first), "fenicsx_newton_best_ms": min(fx_newton_best),
                   "fenicsx_process_ms": [1e3 * v for v in fx_s], "softmanip_process_ms": [1e3 * v for v in cli_s],
                   "softmanip_phases_ms": phases, "max_dx_over_sag": error, "repeats": a.repeats,
                   "load_average": os.getloadavg()}
            rows_out.append(row)
            print(f"| {columns}x{rows} | {driver['triangles']} | {min(fx_newton_first):.0f} / {min(fx_newton_best):.0f} | "
                  f"{1e3 * min(fx_s):.0f} / {1e3 * statistics.median(fx_s):.0f} | {1e3 * best:.0f} / "
                  f"{1e3 * statistics.median(cli_s):.0f} | {solve_ms:.0f} | "
                  f"{min(fx_newton_first) / (1e3 * best):.1f}x | {min(fx_newton_best) / (1e3 * best):.1f}x | "
                  f"{error:.1e} |", flush=True)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return rows_out


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--driver", default="build/bench/softmanip_fenics_driver")
    p.add_argument("--sizes", default="300x30,1001x101", help="columns x rows, comma separated")
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--pin-stiffness", type=float, default=None)
    p.add_argument("--json", help="also write the results here")
    p.add_argument("--whole-process", metavar="CLI", help="time whole `CLI statics` processes (see above)")
    p.add_argument("--fenics-only", metavar="CxR", help=argparse.SUPPRESS)  # one FEniCSx run, JSON on stdout
    a = p.parse_args()
    if a.fenics_only:
        columns, rows = (int(v) for v in a.fenics_only.split("x"))
        print(json.dumps(solve_dolfinx(columns, rows, 1)))
        return
    if not os.path.exists(a.driver):
        sys.exit(f"fenics_compare: driver {a.driver} not found (cmake --build build --target softmanip_fenics_driver)")
    if a.whole_process:
        if not os.path.exists(a.whole_process):
            sys.exit(f"fenics_compare: CLI {a.whole_process} not found (cmake --build build --target softmanip_cli)")
        rows_out = whole_process(a)
        if a.json:
            with open(a.json, "w") as f:
                json.dump(rows_out, f, indent=1)
        return
    extra = ["--pin-stiffness", str(a.pin_stiffness)] if a.pin_stiffness else []
    rows_out = []
    print("| bar | triangles | FEniCSx iterations | FEniCSx first / best [ms] | softmanip mode | iterations | "
          "factorizations | softmanip first / best [ms] | ratio (best) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for size in a.sizes.split(","):
        columns, rows = (int(v) for v in size.split("x"))
        fx = solve_dolfinx(columns, rows, a.repeats)
        for mode in ("automatic", "eigen_ldlt"):
            sm = solve_softmanip(a.driver, columns, rows, a.repeats, extra + ["--mode", mode])
            ratio = fx["best_ms"] / sm["best_ms"]
            rows_out.append({"columns": columns, "rows": rows, "fenicsx": fx, "softmanip": sm, "mode": mode,
                             "ratio": ratio})
            print(f"| {columns}x{rows} | {fx['triangles']} | {fx['iterations']} | {fx['first_ms']:.1f} / "
                  f"{fx['best_ms']:.1f} | {mode} | {sm['iterations']} | {sm['factorizations']} | "
                  f"{sm['first_ms']:.1f} / {sm['best_ms']:.1f} | {ratio:.1f}x |", flush=True)
    if a.json:
        with open(a.json, "w") as f:
            json.dump(rows_out, f, indent=1)


if __name__ == "__main__":
    main()
