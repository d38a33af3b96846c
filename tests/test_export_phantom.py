"""The Phantom modules of every compact catalogue kernel against Phantom's own exact invariants (bit for bit),
derivative consistency and the exact functions, compiled once per session with gfortran and Phantom's flags.

Phantom's ``src/tests/test_kernel.f90`` demands, with a tolerance of ``tiny(0.)`` (i.e. exactly):
``wab0 == wkern(0)``, ``gradh0 == -3*wkern(0)``, ``dphidh0 ==`` the dphidh of ``get_kernel_grav1`` at 0,
``radkern2 == radkern**2``, and get_kernel, wkern/grkern and get_kernel_grav1 giving the same w and dw/dq.
The driver here (our own) checks those at q = 0 in Fortran and prints every routine at ~2400 points per
kernel (a uniform grid, every knot, 0 and R +- 1..4 ulp, beyond R, and the stencil points of the central
differences); Python checks the rest against the exact functions at 30 digits (mpmath).
"""

from __future__ import annotations

import functools
import math
import subprocess

import mpmath
import pytest
import sympy as sp

from kernelsym import catalogue
from kernelsym.analysis.companions import BEYOND, companions
from kernelsym.export import export
from kernelsym.symbols import q
from tests.systools import require

#: the sinc rows' softening is exact in Si and Ci, which Fortran lacks: their export is refused (tests/test_sinc.py)
KERNELS = [k for k in (catalogue.get(i) for i in catalogue.ids())
           if k.compact and not k.id.startswith("sinc-") and companions(k).softening]
#: Phantom's gfortran flags (build/Makefile_defaults_gfortran: FFLAGS and DBLFLAG), warnings as errors
FLAGS = ["-O3", "-Wall", "-Wno-unused-dummy-argument", "-funroll-loops", "-ftree-vectorize", "-std=f2008",
         "-fall-intrinsics", "-fdefault-real-8", "-fdefault-double-8", "-Werror"]
UNIFORM = 1500  # points of the uniform grid on [0, 1.25 R]
STEP = 1e-4  # central-difference step, in units of h (relative to R)
RTOL, ATOL = 2e-14, 1e-15  # against the exact value; values within ATOL of a function's largest |value| absolutely
#: the columns the driver prints per point
COLUMNS = ("w", "dw", "wkern", "grkern", "w1", "dw1", "dphidh", "phi", "force", "gsoft", "drag")

PHYSCON = ("module physcon\n implicit none\n real, parameter :: pi = 3.1415926535897932384626433832795029\n"
           "end module physcon\n")

_SUB = """subroutine run_{i}(path, outpath)
 use kernel_{i}
 implicit none
 character(len=*), intent(in) :: path, outpath
 real :: x, w, dw, w1, dw1, dphidh, pot, fsoft, gsoft, w0, dw0
 integer :: ios, u, v
 call get_kernel(0., 0., w0, dw0)
 open(newunit=v, file=outpath, status='replace')
 write(v, '(a, l2)') 'wab0==wab(0)', wab0 == w0
 write(v, '(a, l2)') 'gradh0==-3*wab(0)', gradh0 == -3.*w0
 write(v, '(a, l2)') 'wab0==wkern(0)', wab0 == wkern(0., 0.)
 call get_kernel_grav1(0., 0., w1, dw1, dphidh)
 write(v, '(a, l2)') 'dphidh0==dphidh(0)', dphidh0 == dphidh
 write(v, '(a, l2)') 'radkern2==radkern**2', radkern2 == radkern**2
 open(newunit=u, file=path, status='old')
 do
    read(u, *, iostat=ios) x
    if (ios /= 0) exit
    call get_kernel(x*x, x, w, dw)
    call get_kernel_grav1(x*x, x, w1, dw1, dphidh)
    call kernel_softening(x*x, x, pot, fsoft)
    call kernel_grad_soft(x*x, x, gsoft)
    write(v, '(11es26.17e3)') w, dw, wkern(x*x, x), grkern(x*x, x), w1, dw1, dphidh, pot, fsoft, gsoft, &
                              wkern_drag(x*x, x)
 enddo
 close(u)
 close(v)
end subroutine run_{i}
"""


def _ulps(x: float, n: int) -> list[float]:
    out, up, down = [], x, x
    for _ in range(n):
        up, down = math.nextafter(up, math.inf), math.nextafter(down, -math.inf)
        out += [up, down]
    return [v for v in out if v >= 0]


def points(kernel) -> dict:
    """{"grid": the accuracy points, "diff": [(x, side)]: central (0) or one-sided (+1/-1) differences}."""
    r = float(kernel.support)
    special = [0.0, r] + [float(k) for k in kernel.knots]
    grid = {r * 1.25 * i / UNIFORM for i in range(UNIFORM + 1)} | {5e-324, 1e-300, 1e-8, 3 * r}
    for s in special:
        grid |= {s, *_ulps(s, 4)}
    h = STEP * r
    diff = []
    for x in sorted(grid):
        if x > 1.2 * r:
            continue
        near = min(abs(x - s) for s in special)
        if near > 2.5 * h:
            diff.append((x, 0))
        elif near < 1e-12 and x > 0:  # a knot +- ulps: one-sided, on the side the point is
            owner = min(special, key=lambda s: abs(x - s))
            diff.append((x, 1 if x >= owner else -1))
    stencil = set()
    for x, side in diff:
        stencil |= {x - h, x + h} if side == 0 else {x + side * h, x + 2 * side * h}
    return {"grid": sorted(grid), "diff": diff, "all": sorted(grid | {s for s in stencil if s >= 0})}


@pytest.fixture(scope="session")
def phantom_runs(tmp_path_factory) -> dict:
    """kernel id -> {"invariants": {name: bool}, "values": {x: row}} from one build of every module."""
    gfortran = require("gfortran")
    folder = tmp_path_factory.mktemp("phantom")
    (folder / "physcon.f90").write_text(PHYSCON)
    sources, subs, calls = ["physcon.f90"], [], []
    for i, kernel in enumerate(KERNELS):
        text = export(kernel, "phantom")
        assert max(len(line) for line in text.splitlines()) <= 132
        renamed = text.replace("module kernel\n", f"module kernel_{i}\n", 1).replace("end module kernel\n",
                                                                                     f"end module kernel_{i}\n")
        assert renamed.count(f"kernel_{i}\n") == 2
        (folder / f"kernel_{i}.f90").write_text(renamed)
        sources.append(f"kernel_{i}.f90")
        subs.append(_SUB.format(i=i))
        calls.append(f" call run_{i}('in_{i}.txt', 'out_{i}.txt')")
        (folder / f"in_{i}.txt").write_text("".join(f"{x!r}\n" for x in points(kernel)["all"]))
    (folder / "driver.f90").write_text("\n".join(subs) + "\nprogram driver\n implicit none\n" + "\n".join(calls)
                                       + "\nend program driver\n")
    done = subprocess.run([gfortran, *FLAGS, *sources, "driver.f90", "-o", "driver"], cwd=folder,
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0 and not done.stderr.strip(), done.stderr
    done = subprocess.run(["./driver"], cwd=folder, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    out = {}
    for i, kernel in enumerate(KERNELS):
        lines = (folder / f"out_{i}.txt").read_text().splitlines()
        inv = {line.split()[0]: line.split()[1] == "T" for line in lines[:5]}
        xs = points(kernel)["all"]
        rows = [tuple(float(v) for v in line.split()) for line in lines[5:]]
        assert len(rows) == len(xs)
        out[kernel.id] = {"invariants": inv, "values": dict(zip(xs, rows, strict=True))}
    return out


@pytest.mark.parametrize("kernel", KERNELS, ids=lambda k: k.id)
def test_phantoms_exact_invariants_hold_bit_for_bit(phantom_runs, kernel):
    run = phantom_runs[kernel.id]
    assert run["invariants"] == {"wab0==wab(0)": True, "gradh0==-3*wab(0)": True, "wab0==wkern(0)": True,
                                 "dphidh0==dphidh(0)": True, "radkern2==radkern**2": True}
    for x, row in run["values"].items():
        v = dict(zip(COLUMNS, row, strict=True))
        assert v["w"] == v["wkern"] == v["w1"] and v["dw"] == v["grkern"] == v["dw1"], (kernel.id, x, v)


@pytest.mark.parametrize("kernel", KERNELS, ids=lambda k: k.id)
def test_derivatives_are_consistent(phantom_runs, kernel):
    """grkern = dw/dq and fsoft = dphi/dq by central (at a knot +- ulp: one-sided) differences of the module's
    own values; dphidh = -phi - q fsoft to rounding."""
    values = phantom_runs[kernel.id]["values"]
    p = points(kernel)
    h = STEP * float(kernel.support)
    col = {name: COLUMNS.index(name) for name in COLUMNS}
    scale = {n: max(abs(row[col[n]]) for x, row in values.items() if x < float(kernel.support)) for n in
             ("dw", "force")}

    table = {name: {y: row[col[name]] for y, row in values.items()} for name in ("w", "phi")}

    def derivative(x, side, name):
        f = table[name]
        if side == 0:
            return (f[x + h] - f[x - h]) / (2 * h)
        return side * (-3 * f[x] + 4 * f[x + side * h] - f[x + 2 * side * h]) / (2 * h)

    for x, side in p["diff"]:
        row = values[x]
        for of, name in (("w", "dw"), ("phi", "force")):
            got = derivative(x, side, of)
            assert abs(got - row[col[name]]) <= 1e-6 * scale[name], (kernel.id, name, x, side, got, row[col[name]])
    for x in p["grid"]:
        row = values[x]
        phi, f, t = row[col["phi"]], row[col["force"]], row[col["dphidh"]]
        assert abs(t - (-phi - x * f)) <= 1e-14 * (abs(phi) + abs(x * f)) + 1e-300, (kernel.id, x, t, phi, f)


# -- accuracy against the exact functions -----------------------------------------------------------------

NAMES = ("w", "dw", "phi", "force", "dphidh", "gsoft", "drag")


@functools.cache
def exact(kernel) -> dict:
    """name -> function x -> mpf at 30 digits (w as stored, the softening of companions, point mass beyond R)."""
    soft = companions(kernel).softening
    columns = {"w": [p.expr for p in kernel.pieces], "dw": list(kernel.derivative(1)),
               "phi": [s.potential for s in soft], "force": [s.force for s in soft],
               "dphidh": [s.dphidh for s in soft], "gsoft": [s.gsoft for s in soft],
               "drag": [q**2 * p.expr for p in kernel.pieces]}
    beyond = {"phi": BEYOND.potential, "force": BEYOND.force, "gsoft": BEYOND.gsoft}
    his = [float(p.hi) for p in kernel.pieces]

    def make(name):
        funcs = [sp.lambdify(q, e, "mpmath") for e in columns[name]]
        zero = mpmath.mpf(sp.N(sp.limit(columns[name][0], q, 0, "+"), 40))
        out = sp.lambdify(q, sp.sympify(beyond.get(name, 0)), "mpmath")

        def f(x):
            # 50 digits: the expanded exact polynomials cancel near R (Wendland C6: dphi/dh ~ (2 - q)^9, O(1) terms);
            # near 0 the closed forms of the softening are differences of terms ~ 1/q^2: digits enough for them
            with mpmath.workdps(50 + (int(-2.2 * math.log10(x)) if 0 < x < 1 else 0)):
                if x == 0:
                    return zero
                for hi, fn in zip(his, funcs, strict=True):
                    if x < hi:
                        return mpmath.mpf(fn(mpmath.mpf(x)))
                return mpmath.mpf(out(mpmath.mpf(x)))
        return f

    return {name: make(name) for name in NAMES}


def accuracy(kernel, values: dict, names=NAMES, column=None, grid=None) -> dict:
    """name -> (worst relative error, at q); asserts each within RTOL (ATOL of the largest |value|)."""
    column = column or {n: COLUMNS.index(n) for n in names}
    grid = grid if grid is not None else points(kernel)["grid"]
    worst = {}
    for name in names:
        f = exact(kernel)[name]
        want = [float(f(x)) for x in grid]
        scale = max(abs(v) for v, x in zip(want, grid, strict=True) if x > 1e-3 and abs(v) < 1e300)
        err_at = (0.0, 0.0)
        for x, b in zip(grid, want, strict=True):
            a = values[x][column[name]]
            if math.isinf(b):
                assert a == b, (kernel.id, name, x, a, b)
                continue
            err = abs(a - b)
            assert err <= RTOL * abs(b) or err <= ATOL * scale, (kernel.id, name, x, a, b, err / abs(b or 1))
            if abs(b) > ATOL * scale and err / abs(b) > err_at[0]:
                err_at = (err / abs(b), x)
        worst[name] = err_at
    return worst


@pytest.mark.parametrize("kernel", KERNELS, ids=lambda k: k.id)
def test_every_routine_agrees_with_the_exact_functions(phantom_runs, kernel):
    accuracy(kernel, phantom_runs[kernel.id]["values"])


def test_catalogue_names_carry_the_usual_names():
    """Phantom's tests branch on 'cubic' (neighbour numbers, gradh) and 'quintic' (dust) in kernelname."""
    lines = {k: export(catalogue.get(k), "phantom").splitlines() for k in ("b-spline", "q-spline",
                                                                            "m5-quartic-spline")}
    assert " character(len=19), public :: kernelname = 'cubic (M4) B-spline'" in lines["b-spline"]
    assert " character(len=21), public :: kernelname = 'quintic (M6) Q-spline'" in lines["q-spline"]
    assert " character(len=19), public :: kernelname = 'quartic (M5) spline'" in lines["m5-quartic-spline"]
    named = export(catalogue.get("b-spline"), "phantom", name="M_4 cubic").splitlines()
    assert " character(len=9), public :: kernelname = 'M_4 cubic'" in named
