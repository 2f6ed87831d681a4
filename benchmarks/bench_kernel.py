"""The FE's explicit step against a floor kernel of its own, and against a baseline commit: run
``python benchmarks/bench_kernel.py [--elements 400] [--repeats 3] [--sizes N,N,...]
[--implicit] [--small] [--reference] [--baseline COMMIT] [--json FILE]``.

Everything is timed in CPU seconds of the process (``time.process_time``: on a shared machine the
wall clock also counts the time other processes hold the cores), best of ``--repeats``, compiled
code warm (the kernels loaded once before any timing). Printed:

1. **The floor** (:func:`floor_steps`): a minimal explicit 1D radial elastic kernel written as one
   would write it to be quick (P1 elements, one point, lumped mass, small-strain rates, bulk
   viscosity (linear + quadratic), the stable step taken as the minimum over the elements at every
   step; no plasticity, no energies, no contacts), on the FE's own mesh of the default scene, in
   ns per element-step; beside it, in the same process, the FE's explicit run of the default scene
   (``scenes/default.toml``) at ``--elements`` powder elements to its end (no frames): ns per
   element-step, its steps, and the ratio to the floor. ``--sizes`` adds more powder element
   counts (the same table).
2. ``--implicit``: the implicit integrator (HHT-alpha) on the default scene at 25 and 100 powder
   elements: CPU time per step, per Newton iteration and per element-step.
3. ``--small``: whole runs of small meshes (8 and 25 powder elements, as the validity atlas and the
   claims audit run them): prepare (mesh, plan) plus run, per run.
4. ``--reference``: the 3000-element default scene to its end: ``rho_end`` against 2912.9 kg/m^3
   (within 0.05 %), its CPU seconds.

``--baseline COMMIT`` runs the same measurements, in the same sitting, with the code of another
commit too (a clean ``git archive`` extracted once into the temporary directory, as
``benchmarks/bench_ends.py`` does): each set in a fresh child process, this tree's and the
baseline's alternating ``--repeats`` times, each child timing the floor kernel beside its FE
runs; printed: the ratios this / baseline of the FE's costs (and of its floor, which shows how far
the two children's machine differed). Without ``--baseline`` everything runs in this process.
"""
import argparse
import json
import subprocess
import sys
from pathlib import Path

from bench_ends import baseline_dir  # a clean checkout of a commit, extracted once

ROOT = Path(__file__).resolve().parents[1]
#: main as this work found it (before the kernel work of issue 27)
BASELINE = "e9e3d52"
#: the 3000-element reference: the default scene's rho_end, and the tolerance on it
REFERENCE_RHO, REFERENCE_TOL = 2912.9, 5e-4

#: What each measurement runs; a child process runs it with the code of its working directory.
CHILD = r'''
import json, math, sys, time
from collections import namedtuple
sys.path.insert(0, ".")
import numpy as np
from numba import njit

try:
    from fem.settings import load_scene
except ImportError:
    from lumped.scene import load_scene
import fem


#: The floor kernel's arrays: nodal radii, velocities, forces; per element radial and hoop stress;
#: reciprocal nodal and element masses, element masses; moduli lambda, 2 G, K + 4 G / 3.
FloorMesh = namedtuple("FloorMesh", "x v f sr st inv_mn inv_me mass_e lam G2 Mmod")
#: ... and its numbers: viscosity coefficients, cfl, the pulse (amplitude, period: sin^2).
FloorNumerics = namedtuple("FloorNumerics", "cl cq cfl p_m T")


@njit(cache=False, error_model="numpy")
def floor_steps(mesh, num, nsteps):
    """The floor kernel: ``nsteps`` explicit steps of an elastic 1D radial mesh (see the module):
    ``mesh`` a :data:`FloorMesh` (its ``x``, ``v``, ``f``, ``sr``, ``st`` advanced in place), ``num``
    a :data:`FloorNumerics`."""
    x, v, f, sr, st = mesh.x, mesh.v, mesh.f, mesh.sr, mesh.st
    inv_mn, inv_me, mass_e = mesh.inv_mn, mesh.inv_me, mesh.mass_e
    lam, G2, Mmod = mesh.lam, mesh.G2, mesh.Mmod
    cl, cq, cfl, p_m, T = num.cl, num.cq, num.cfl, num.p_m, num.T
    N = x.size
    n = N - 1
    two_pi = 2.0 * math.pi
    t = 0.0
    dt_prev = 0.0
    dt = 1e-12
    for _ in range(nsteps):
        dt_mid = 0.5 * (dt_prev + dt)
        for i in range(N):
            v[i] += dt_mid * f[i] * inv_mn[i]
        v[0] = 0.0  # the inner node held (the rod)
        for i in range(N):
            x[i] += dt * v[i]
            f[i] = 0.0
        rate = 0.0
        for e in range(n):
            h = x[e + 1] - x[e]
            rc = 0.5 * (x[e + 1] + x[e])
            ih = 1.0 / h
            irc = 1.0 / rc
            dr = (v[e + 1] - v[e]) * ih
            dth = 0.5 * (v[e + 1] + v[e]) * irc
            tr = dr + dth
            s_r = sr[e] + dt * ((lam[e] + G2[e]) * dr + lam[e] * dth)
            s_t = st[e] + dt * (lam[e] * dr + (lam[e] + G2[e]) * dth)
            sr[e] = s_r
            st[e] = s_t
            c = math.sqrt(Mmod[e] * two_pi * rc * h * inv_me[e])
            qn = 0.0
            Q = 0.0
            if tr < 0.0:
                qn = mass_e[e] * irc / two_pi * (cl * c * (-tr) + cq * h * tr * tr)
                Q = cl * c - cq * h * tr
            re = (Q + math.sqrt(Q * Q + c * c)) * ih
            if re > rate:
                rate = re
            a = two_pi * rc * (s_r - qn)
            b = math.pi * h * (s_t - qn)
            f[e] += a - b
            f[e + 1] -= a + b
        t += dt
        s = math.sin(math.pi * t / T)
        f[N - 1] -= two_pi * x[N - 1] * p_m * s * s
        dt_prev = dt
        dt = cfl / rate
    return t


def scene(n, **over):
    return load_scene("scenes/default.toml", {"fem.elements_powder": n, "fem.output_every": 10 ** 8, **over})


def plan_of(sc):
    try:
        return fem.prepare(sc, max_steps=1e13, max_work=1e16)
    except TypeError:
        return fem.prepare(sc, max_steps=1e13)


def floor_inputs(model, s):
    """The floor's mesh (a :data:`FloorMesh` at rest) and numbers: the model's radii (the
    powder/shell interface as one node), its materials at rest (the powder at its loose porosity),
    its masses."""
    r = np.array(model.r0, dtype=float)
    if model.split < model.n_elements:
        r = np.delete(r, model.split + 1)
    n = r.size - 1
    E = np.where(model.region == 0, model.Eb * (1.0 - model.theta0) ** (5.0 / 3.0), model.Eb)
    K, G = E / (3.0 * (1.0 - 2.0 * model.nu)), E / (2.0 * (1.0 + model.nu))
    me = model.rho0 * np.pi * (r[1:] ** 2 - r[:-1] ** 2)
    mn = np.zeros(n + 1)
    mn[:-1] += 0.5 * me
    mn[1:] += 0.5 * me
    mesh = FloorMesh(r, np.zeros(n + 1), np.zeros(n + 1), np.zeros(n), np.zeros(n), 1.0 / mn, 1.0 / me, me,
                     K - 2.0 * G / 3.0, 2.0 * G, K + 4.0 * G / 3.0)
    pulse = model.pulse if hasattr(model, "pulse") else model  # (older models: p_m, T of their own)
    num = FloorNumerics(s.fem.viscosity_linear, s.fem.viscosity_quadratic, s.fem.cfl, pulse.p_m, pulse.T)
    return mesh, num


def floor_cost(model, s, nsteps):
    """CPU ns per element-step of the floor kernel on ``model``'s mesh."""
    mesh, num = floor_inputs(model, s)
    n = mesh.sr.size
    def fresh():  # the mesh at rest again
        z = np.zeros
        return mesh._replace(x=mesh.x.copy(), v=z(n + 1), f=z(n + 1), sr=z(n), st=z(n))
    floor_steps(fresh(), num, 10)
    m = fresh()
    t0 = time.process_time()
    floor_steps(m, num, nsteps)
    return 1e9 * (time.process_time() - t0) / (nsteps * n)


def timed_run(plan):
    t0, w0 = time.process_time(), time.perf_counter()
    r = fem.run(plan)
    return time.process_time() - t0, time.perf_counter() - w0, r


def explicit(n):
    """The FE's explicit run of the default scene at ``n`` powder elements beside the floor."""
    s = scene(n, **{"fem.integrator": "explicit"})
    plan = plan_of(s)
    cpu, wall, r = timed_run(plan)
    ne = plan.model.n_elements
    fl = floor_cost(plan.model, s, max(2000, min(40000, int(2e7 / ne))))
    return {"n_powder": n, "elements": ne, "steps": r.steps, "cpu_s": cpu, "wall_s": wall,
            "ns": 1e9 * cpu / (r.steps * ne), "floor_ns": fl, "rho_end": r.rho_end,
            "energy_residual": r.energy_residual, "ended_by": r.ended_by}


def implicit(n):
    """The implicit run of the default scene at ``n`` powder elements: per step, per Newton
    iteration (counted by wrapping the stepper's Newton iteration), per element-step."""
    from fem import implicit as imp
    s = scene(n, **{"fem.integrator": "implicit"})
    plan = plan_of(s)
    count = {"it": 0}
    newton = imp.HHTStepper._newton
    def counted(self, *a, **k):
        before = self.iterations
        out = newton(self, *a, **k)
        count["it"] += self.iterations - before
        return out
    imp.HHTStepper._newton = counted
    try:
        cpu, wall, r = timed_run(plan)
    finally:
        imp.HHTStepper._newton = newton
    ne = plan.model.n_elements
    return {"n_powder": n, "elements": ne, "steps": r.steps, "iterations": count["it"], "cpu_s": cpu,
            "us_step": 1e6 * cpu / r.steps, "us_iteration": 1e6 * cpu / max(count["it"], 1),
            "ns": 1e9 * cpu / (r.steps * ne), "rho_end": r.rho_end, "energy_residual": r.energy_residual}


def small(n, integrator):
    """A whole small run, prepare (mesh, plan, lumped solve) plus run."""
    s = scene(n, **{"fem.integrator": integrator})
    t0 = time.process_time()
    plan = plan_of(s)
    t1 = time.process_time()
    r = fem.run(plan)
    t2 = time.process_time()
    return {"n_powder": n, "integrator": integrator, "prepare_ms": 1e3 * (t1 - t0), "run_ms": 1e3 * (t2 - t1),
            "total_ms": 1e3 * (t2 - t0), "steps": r.steps, "rho_end": r.rho_end}


what = json.loads(sys.argv[1])
for integ in ("explicit", "implicit"):  # the compiled kernels loaded (or compiled) first
    fem.run(plan_of(scene(10, **{"fem.integrator": integ, "fem.t_max": 1e-6})))
out = {"explicit": [explicit(n) for n in what.get("sizes", [])]}
if what.get("implicit"):
    out["implicit"] = [implicit(n) for n in (25, 100)]
if what.get("small"):
    for n in (8, 25):  # once untimed: the first run of a size pays for the lumped solve's set-up
        small(n, "explicit")
    out["small"] = [min((small(n, i) for _ in range(5)), key=lambda d: d["total_ms"])
                    for n in (8, 25) for i in ("explicit", "implicit")]
if what.get("reference"):
    out["reference"] = explicit(3000)
print("RESULT " + json.dumps(out))
'''


def measure(cwd, what):
    """One child process with the code of ``cwd``: the measurements ``what`` (see :data:`CHILD`)."""
    p = subprocess.run([sys.executable, "-c", CHILD, json.dumps(what)], cwd=cwd, capture_output=True,
                       text=True)
    lines = [ln for ln in p.stdout.splitlines() if ln.startswith("RESULT ")]
    if p.returncode != 0 or not lines:
        raise RuntimeError(f"the measurement in {cwd} failed:\n{p.stderr[-2000:]}")
    return json.loads(lines[-1][len("RESULT "):])


def best(runs, key, field="cpu_s"):
    """Per entry of ``runs[*][key]`` (lists of dicts in the same order) the one with the least ``field``."""
    return [min(group, key=lambda d: d[field]) for group in zip(*(r[key] for r in runs), strict=True)]


def merge(runs):
    out = {"explicit": best(runs, "explicit")}
    for key, field in (("implicit", "cpu_s"), ("small", "total_ms")):
        if key in runs[0]:
            out[key] = best(runs, key, field)
    if "reference" in runs[0]:
        out["reference"] = min((r["reference"] for r in runs), key=lambda d: d["cpu_s"])
    # the floor: its best over all repeats and sizes of a run, per element count
    for row, group in zip(out["explicit"], zip(*(r["explicit"] for r in runs), strict=True), strict=True):
        row["floor_ns"] = min(d["floor_ns"] for d in group)
    return out


def _vs(r, b, keys):
    """The ratios this / baseline of the measurements ``keys`` (``(name, key)`` pairs), or ""."""
    if b is None:
        return ""
    return "; this/baseline " + ", ".join(f"{name} {r[k] / b[k]:.3f}" for name, k in keys)


def report(label, res, base=None):
    print(f"{label}:")
    print(f"  {'powder el.':>10s} {'elements':>8s} {'steps':>8s} {'FE ns/el-step':>14s} {'floor ns':>9s} "
          f"{'FE/floor':>8s}" + (f" {'FE this/baseline':>17s} {'floor this/baseline':>20s}" if base else ""))
    for k, r in enumerate(res["explicit"]):
        line = (f"  {r['n_powder']:10d} {r['elements']:8d} {r['steps']:8d} {r['ns']:14.1f} "
                f"{r['floor_ns']:9.1f} {r['ns'] / r['floor_ns']:8.2f}")
        if base:
            b = base["explicit"][k]
            line += f" {r['ns'] / b['ns']:17.3f} {r['floor_ns'] / b['floor_ns']:20.3f}"
        print(line + f"   rho_end {r['rho_end']:.3f}, energy residual {r['energy_residual']:+.1e}")
    for k, r in enumerate(res.get("implicit", [])):
        b = base["implicit"][k] if base else None
        print(f"  implicit, {r['n_powder']} powder elements: {r['steps']} steps, {r['iterations']} Newton "
              f"iterations, {r['us_step']:.1f} us per step, {r['us_iteration']:.1f} us per iteration, "
              f"{r['ns']:.0f} ns per element-step"
              + _vs(r, b, (("per step", "us_step"), ("per iteration", "us_iteration")))
              + f"; rho_end {r['rho_end']:.3f}, energy residual {r['energy_residual']:+.1e}")
    for k, r in enumerate(res.get("small", [])):
        b = base["small"][k] if base else None
        print(f"  small run, {r['n_powder']} powder elements, {r['integrator']}: prepare "
              f"{r['prepare_ms']:.1f} ms + run {r['run_ms']:.1f} ms = {r['total_ms']:.1f} ms "
              f"({r['steps']} steps)" + _vs(r, b, (("per run", "total_ms"),)))
    if "reference" in res:
        r = res["reference"]
        b = base["reference"] if base else None
        ok = abs(r["rho_end"] / REFERENCE_RHO - 1.0) <= REFERENCE_TOL
        print(f"  3000 powder elements: rho_end {r['rho_end']:.2f} ({'within' if ok else 'NOT within'} "
              f"{100 * REFERENCE_TOL:g} % of {REFERENCE_RHO}), {r['steps']} steps, {r['cpu_s']:.1f} CPU s "
              f"({r['wall_s']:.1f} s wall), {r['ns']:.1f} ns per element-step = "
              f"{r['ns'] / r['floor_ns']:.2f}x the floor" + _vs(r, b, (("CPU time", "cpu_s"),)))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--elements", type=int, default=400, help="powder elements of the main comparison (400)")
    ap.add_argument("--sizes", default="", help="more powder element counts, separated by commas")
    ap.add_argument("--repeats", type=int, default=3, help="repeats, the best of which counts (3)")
    ap.add_argument("--implicit", action="store_true", help="the implicit integrator's cost per step")
    ap.add_argument("--small", action="store_true", help="whole small runs (8, 25 powder elements)")
    ap.add_argument("--reference", action="store_true", help="the 3000-element default scene to its end")
    ap.add_argument("--baseline", nargs="?", const=BASELINE, default=None, metavar="COMMIT",
                    help=f"also measure the code of COMMIT (default {BASELINE}, main before this work)")
    ap.add_argument("--json", default=None, help="write the measurements to this file")
    args = ap.parse_args()
    sizes = sorted({args.elements, *(int(s) for s in args.sizes.split(",") if s.strip())})
    what = {"sizes": sizes, "implicit": args.implicit, "small": args.small}
    ref = {"sizes": [], "reference": True}
    this, base = [], []
    base_dir = baseline_dir(args.baseline) if args.baseline else None
    for _ in range(args.repeats):
        this.append(measure(ROOT, what))
        if base_dir:
            base.append(measure(base_dir, what))
    res = {"this": merge(this)}
    if args.reference:  # once each: a run of minutes
        res["this"]["reference"] = measure(ROOT, ref)["reference"]
        if base_dir:
            base_ref = measure(base_dir, ref)["reference"]
    if base_dir:
        res["baseline"] = merge(base)
        if args.reference:
            res["baseline"]["reference"] = base_ref
        report(f"baseline ({args.baseline})", res["baseline"])
    report("this tree", res["this"], res.get("baseline"))
    if args.json:
        Path(args.json).write_text(json.dumps(res, indent=1))


if __name__ == "__main__":
    main()
