"""The replay's fast integrator: gl-gym's CVODES integrator, but on GreenLight's right-hand side
and its Jacobian compiled to C with the system compiler instead of CasADi's interpreter.

The solver and its tolerances (abstol = reltol = 1e-4) are those of gl-gym's ``define_model``;
the cost of each right-hand-side and Jacobian evaluation falls, and CVODES starts each 5-min
interval with a 2-s trial step instead of its own estimate (about 5e-5 s here), which saves the
ramp-up steps after every restart. The error control is unchanged, so the result is another
solution at the same tolerance. What was measured before choosing this
(``benchmarks/replay_throughput.py`` prints the current figures):

* CVODES spends most of a 5-min control step in the model: about 50 internal steps, 63
  right-hand-side evaluations (≈ 8.5 µs each, 1,905 interpreted SX instructions) and 12
  Jacobian evaluations (≈ 18 µs each) per step from a fresh start;
* CasADi's ``jit`` options do not reach the CVODES plugin's internal functions, but an
  integrator built on an ``external`` (compiled) DAE function whose library also holds
  ``jac_<name>`` uses the compiled Jacobian: 2.6× faster per step, identical result to
  round-off (max 0.003 °C over every context, from the sampled boiler and CO2 feedback);
* a 2-s first step: a further 1.1–1.15× (max 0.006 °C, 0.10 pp, 1.5 ppm from the reference
  over every context); 1e-3 tolerances instead: 1.25× but 0.49 pp and 4.7 ppm, at the edge
  of the tolerance, so not used; the dense LAPACK or CSparse linear solvers, a lower maximum
  BDF order and ``-O3 -march=native`` gave nothing measurable;
* a fixed-step linearly implicit scheme (ROS2, one Jacobian per 5-min step, 10 × 30 s) was
  6× faster but missed the accuracy tolerance on 26 of 40 contexts and blew up on 14 (vents
  open: the stack-driven ventilation flux is stiff and ∝ √ΔT, so one linearisation per step
  does not hold); refreshing the Jacobian every sub-step did not cure it. Not used.

The library is generated once, compiled and cached by a hash of its C source, the compiler
and its flags under ``<glaudit cache>/compiled/`` (:func:`glaudit.paths.cache_dir`), written
atomically (parallel workers may race; the last rename wins and all copies are equal).
"""
from __future__ import annotations

import hashlib
import logging
import os
import shlex
import shutil
import subprocess
import tempfile
from functools import lru_cache
from pathlib import Path

from glaudit import paths
from glaudit.errors import ConfigError

log = logging.getLogger(__name__)

#: gl-gym 0.3.2's CVODES options (``gl_gym.models.GreenLight.utils.define_model``) and the
#: first trial step of each 5-min interval (s), chosen by measurement (see the module doc).
CVODES_OPTIONS = {"abstol": 1e-4, "reltol": 1e-4, "max_num_steps": 7e4, "step0": 2.0}
#: ``-ffp-contract=off``: a compiler that would fuse ``a*b + c`` into one rounding (clang, or gcc
#: with an FMA target) gives other last bits, which the replay's CO2 proxy can amplify (see
#: :mod:`glaudit.tolerances`). ``$GLAUDIT_CFLAGS`` adds flags (the reproducibility test builds
#: the model with FMA contraction through it).
COMPILER_FLAGS = ("-O2", "-ffp-contract=off", "-shared", "-fPIC")
EXTRA_FLAGS_ENV = "GLAUDIT_CFLAGS"


def compiler_flags() -> tuple[str, ...]:
    """:data:`COMPILER_FLAGS` and the words of ``$GLAUDIT_CFLAGS``."""
    return COMPILER_FLAGS + tuple(shlex.split(os.environ.get(EXTRA_FLAGS_ENV, "")))
NX, NU, ND, NP = 28, 6, 10, 208
#: Inputs (t, x, z, p, u) the compiled model is differentiable in: the states only. CVODES needs
#: nothing else (the Newton matrix), and the full Jacobian with its weather, parameter and
#: control blocks costs 8,637 instructions against 3,282; derivatives of a replay with respect
#: to parameters are therefore not available from this model (use ``method="cvodes"``).
DIFFERENTIABLE = (False, True, True, False, False)


def compiler() -> str | None:
    """The C compiler (``$CC``, else ``cc`` or ``gcc`` on PATH), or None."""
    for name in (os.environ.get("CC"), "cc", "gcc"):
        if name and shutil.which(name):
            return shutil.which(name)
    return None


#: Extra sources a replay can add to the main compartment's balances (:data:`SOURCES` order,
#: units per square metre of floor): heat into the air, water vapour, CO2. They enter GreenLight's
#: derivatives of air temperature (state 2, divided by capAir, parameter 112), vapour pressure
#: (state 15, divided by the vapour capacity mWater hAir / (R (T_air + 273.15)), GreenLight's
#: a[35]) and CO2 concentration (state 0, divided by capCo2Air, parameter 122).
SOURCES = ("heat_W_m2", "vapour_kg_m2_s", "co2_mg_m2_s")
NS = len(SOURCES)


def greenlight_dae(sources: bool = False):
    """GreenLight's ODE as a CasADi DAE function with the integrator's input and output names
    (t, x, z, p, u → ode, alg, quad, zero); ``p`` is the 10 weather values then the 208
    parameters, as in gl-gym, and with ``sources`` then the three :data:`SOURCES` (a separate
    function, so that a replay without sources runs the unchanged model)."""
    import casadi as ca
    from gl_gym.models.GreenLight.ode import ODE

    t, z = ca.SX.sym("t"), ca.SX.sym("z", 0)
    x, u = ca.SX.sym("x", NX), ca.SX.sym("u", NU)
    p = ca.SX.sym("p", ND + NP + (NS if sources else 0))
    w, par = p[:ND], p[ND:ND + NP]
    ode = ODE(x, u, w, par)
    name = "glaudit_greenlight_ode"
    if sources:
        s = p[ND + NP:]
        cap_vp = par[38] * par[48] / (par[39] * (x[2] + 273.15))  # GreenLight's a[35], kg m-2 Pa-1
        add = ca.SX.zeros(NX)
        add[2] = s[0] / par[112]
        add[15] = s[1] / cap_vp
        add[0] = s[2] / par[122]
        ode = ode + add
        name += "_sources"
    empty = ca.SX(0, 1)
    return ca.Function(name, [t, x, z, p, u], [ode, empty, empty, empty],
                       ["t", "x", "z", "p", "u"], ["ode", "alg", "quad", "zero"],
                       {"is_diff_in": list(DIFFERENTIABLE)})


def compiled(fn, directory: Path | None = None):
    """``fn`` and its Jacobian as generated C in one shared library, loaded with
    ``casadi.external`` (which finds ``jac_<name>`` there), or None without a working C
    compiler (with a warning)."""
    import casadi as ca
    cc = compiler()
    if cc is None:
        log.warning("no C compiler found (set CC): the replay falls back to interpreted CVODES")
        return None
    directory = Path(directory or paths.cache_dir() / "compiled")
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"cannot keep the compiled GreenLight model in {directory} "
                          f"({exc.strerror or exc}); point $GLAUDIT_CACHE at a writable "
                          "folder") from None
    with tempfile.TemporaryDirectory(dir=directory) as tmp:
        src = Path(tmp) / f"{fn.name()}.c"
        gen = ca.CodeGenerator(src.name, {"with_header": False})
        gen.add(fn)
        gen.add(fn.jacobian())
        cwd = os.getcwd()
        try:
            os.chdir(tmp)
            gen.generate()
        finally:
            os.chdir(cwd)
        flags = compiler_flags()
        key = hashlib.sha256(src.read_bytes() + repr((ca.__version__, cc, flags))
                             .encode()).hexdigest()[:16]
        lib = directory / f"{fn.name()}-{key}.so"
        if not lib.exists():
            out = Path(tmp) / lib.name
            done = subprocess.run([cc, *flags, str(src), "-o", str(out), "-lm"],
                                  capture_output=True, text=True)
            if done.returncode != 0:
                log.warning("compiling GreenLight failed (%s): interpreted CVODES is used",
                            (done.stderr.strip().splitlines() or [done.returncode])[-1])
                return None
            os.replace(out, lib)
    return ca.external(fn.name(), str(lib), {"is_diff_in": list(DIFFERENTIABLE)})


@lru_cache(maxsize=8)
def cvodes(dt: float, compile_model: bool = True, sources: bool = False):
    """gl-gym's CVODES integrator over ``dt`` seconds (x0, u, p → xf), on the compiled model
    when ``compile_model`` and a compiler is available, else on CasADi's interpreted one; with
    ``sources``, on :func:`greenlight_dae` with the three extra source terms at the end of p."""
    import casadi as ca

    dae = greenlight_dae(sources)
    oracle = (compiled(dae) if compile_model else None) or dae
    return ca.integrator("F", "cvodes", oracle, 0.0, dt, dict(CVODES_OPTIONS))
