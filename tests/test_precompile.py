"""The compile helper (sph.solver.precompile): a second process that fills numba's cache.

What it must guarantee is that it changes nothing but time: the same results with and without it,
a clean fallback when it fails, is killed or is turned off, and no process left behind.
"""

from __future__ import annotations

import pytest

from sph.solver import precompile


def test_commands_with_and_without_helper():
    """``sph shocktube`` as ``sph bench`` times it: empty caches (the helper compiles the time loop), a new
    kernel with the solver cached (the helper compiles its force block), warm (no helper): every result
    the same as without a helper, timing aside."""
    from sph.studies.compile_time import commands

    data = commands("b-spline", "q-spline", repeats=1)
    jobs = {"cold": [{"job": "advance", "answer": "done"}], "new_kernel": [{"job": "force", "answer": "done"}],
            "warm": []}
    for name, expected in jobs.items():
        assert data[name]["results_equal"], name
        assert data[name]["helper"]["runs"][0]["compile_helper"] == expected, name
        assert data[name]["no_helper"]["runs"][0]["compile_helper"] == [], name
        assert data[name]["ratio"] > 0 and data[name]["helper"]["median_cpu_s"] > 0


def test_failed_job_is_answered_and_reported():
    with precompile.session():
        job = precompile.force_job("/nonexistent/k_x_d1_0123456789ab.py", "/nonexistent/sph_loops_0123456789abcdef.py")
        assert precompile.submit(job)
        before = len(precompile.log())
        precompile.wait(job)
        assert precompile.log()[before:] == [{"job": "force", "answer": "failed"}]
        helper = precompile._session["helper"]
    assert helper.process.poll() is not None  # the session reaped it


def test_helper_killed_means_no_answer_not_a_hang():
    with precompile.session():
        precompile.start()
        helper = precompile._session["helper"]
        helper.process.kill()
        helper.process.wait()
        job = precompile.advance_job(False)
        precompile.submit(job)  # the pipe may or may not take the line: either way no answer comes
        before = len(precompile.log())
        precompile.wait(job)
        assert precompile.log()[before:] in ([], [{"job": "advance", "answer": "none"}])


def test_unknown_job_and_odd_lines():
    with precompile.session():
        assert precompile.submit("compile\teverything")
        precompile.wait("compile\teverything")
        assert precompile.log()[-1] == {"job": "compile", "answer": "failed"}
        assert not precompile._session["helper"].send("two\nlines")


def test_no_helper_outside_a_session_or_when_turned_off(monkeypatch):
    assert not precompile.enabled()
    assert not precompile.submit(precompile.advance_job(False))
    assert precompile._session["helper"] is None
    monkeypatch.setenv("SPH_COMPILE_HELPER", "0")
    with precompile.session():
        assert not precompile.enabled()
        assert not precompile.submit(precompile.advance_job(False))
        assert precompile._session["helper"] is None


def test_session_kills_a_helper_still_compiling():
    """A run that stops before it needs the time loop (bad input) does not wait for the helper."""
    with precompile.session():
        precompile.submit("advance\t0")  # may be cached in this tree: then it answers at once
        helper = precompile._session["helper"]
    assert helper.process.poll() is not None


def test_cached_reads_numbas_index():
    from sph.run import run_shocktube
    from sph.solver import passes
    from sph.solver.integrate import _keyed_advance, advancer_cached
    from sph.solver.loopgen import loop_module

    run_shocktube("b-spline", particles=40, steps=2)  # compiles (or loads) and caches everything
    from kernelsym import catalogue
    from kernelsym.numeric.codegen import numeric

    loops = loop_module(numeric(catalogue.get("b-spline"), 1))
    assert precompile.cached(loops.force_block.py_func, passes.FORCE_BLOCK.signature.args)
    assert not precompile.cached(loops.force_block.py_func, passes.DENSITY_BLOCK.signature.args)
    assert advancer_cached(False)
    never = passes.keyed(_keyed_advance(False), "f" * 64)  # a name numba has never cached
    assert not precompile.cached(never, ())
    assert not precompile.cached(object(), ())  # anything odd reads as "not cached"


@pytest.mark.parametrize("path", ["/nonexistent/k_x_d1_0123456789ab.py", __file__])
def test_helper_loader_refuses_what_is_not_an_intact_generated_module(path):
    from kernelsym.errors import KernelError
    from kernelsym.numeric.generated import load_verified

    with pytest.raises((KernelError, ValueError)):
        load_verified(path)


def test_helper_starts_early_for_a_kernel_not_yet_generated(monkeypatch, tmp_path):
    """``sph shocktube`` starts the helper before SymPy runs when the catalogue kernel has no module on disk."""
    from kernelsym.numeric.generated import module_on_disk
    from sph.run import prepare_compile

    monkeypatch.setenv("KERNELSYM_CACHE", str(tmp_path))
    assert not module_on_disk("b-spline")
    with precompile.session():
        prepare_compile(False, new_kernel=not module_on_disk("b-spline"))
        assert precompile._session["helper"] is not None
    (tmp_path / "k_b_spline_d1_0123456789ab.py").write_text("")
    assert module_on_disk("b-spline") and not module_on_disk("b-splines") and not module_on_disk("b-spline", 2)
    with precompile.session():
        prepare_compile(False)  # a kernel not known to be new: nothing started for it
        helper = precompile._session["helper"]
        assert helper is None or precompile.advance_job(False) in helper.sent
