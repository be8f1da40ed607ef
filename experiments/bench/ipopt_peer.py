"""IPOPT (cyipopt) as the peer on jaxpallet's own problem.

    .venv/bin/python experiments/bench/ipopt_peer.py --orders 8 20 50 --limits none default

The same problem as the presets solve: the Fourier family's free values (the
rest-to-rest constraints exact by construction), the same smoothed energy (sgn → tanh,
|·| → √(x² + w²) − w) through the same continuation (8 geometric stages of smoothing width
from 100 down to 0.01, each warm-started from the last), from the 3-4-5 path, on the order's
default grid; under limits the sampled limits (peak speed, motor and reducer torque per
joint and sample, RMS torque per joint) as inequality constraints. Gradients, constraint
Jacobians and Hessians of the Lagrangian are exact, from JAX (up to 300 free values; above,
IPOPT's limited-memory quasi-Newton Hessian). The answer is the exact energy of the best
stage's iterate within the limits, checked on the dense grid as every jaxpallet result is.
Times exclude JAX's compilation (a first evaluation before the clock starts). Needs cyipopt
(``pip install -e '.[bench]'``, which builds it against Debian's coinor-libipopt-dev).
"""

from __future__ import annotations

import argparse
import time

import jax
import jax.numpy as jnp
import numpy as np

import jaxpallet as jp
from jaxpallet.search.objective import constraint_values, objective

WIDTHS = tuple(float(w) for w in np.geomspace(100.0, 0.01, 8))
EXACT_HESSIAN_MAX_DIM = 300
MAX_JACOBIAN_ENTRIES = 20_000_000  # a dense constraint Jacobian beyond this is not attempted (M = 600 under limits: 1.5e8)
STAGE_CPU_S = 15.0  # IPOPT's max_cpu_time per continuation stage (8 stages: at most 2 minutes a problem)


class TooLarge(Exception):
    """The problem is beyond what this dense formulation can take."""


class _Programs:
    """The smoothed problem's functions, jitted once with the smoothing width an argument
    (every stage of the continuation runs the same compiled programs)."""

    def __init__(self, problem, scale: float):
        def f(z, w):
            return objective(problem, z, jp.Smoothing(w, w)) / scale

        def c(z, w):
            return jnp.concatenate([x.reshape(-1) for x in constraint_values(problem, z, jp.Smoothing(w, w))])

        self.constrained = problem.constrained
        self.f, self.g = jax.jit(f), jax.jit(jax.grad(f))
        if self.constrained:
            self.c, self.jac = jax.jit(c), jax.jit(jax.jacfwd(c))
            self.h = jax.jit(jax.hessian(lambda z, w, sigma, lam: sigma * f(z, w) + lam @ c(z, w)))
        else:
            self.h = jax.jit(jax.hessian(lambda z, w, sigma, lam: sigma * f(z, w)))
        self.lower = np.tril_indices(problem.dim)


class _Stage:
    """The NLP of one continuation stage (one smoothing width) for cyipopt."""

    def __init__(self, programs: _Programs, width: float):
        self.p, self.w = programs, jnp.asarray(width)
        self.constrained = programs.constrained

    def objective(self, z):
        return float(self.p.f(z, self.w))

    def gradient(self, z):
        return np.asarray(self.p.g(z, self.w))

    def constraints(self, z):
        return np.asarray(self.p.c(z, self.w)) if self.constrained else np.zeros(0)

    def jacobian(self, z):
        return np.asarray(self.p.jac(z, self.w)).reshape(-1) if self.constrained else np.zeros(0)

    def hessianstructure(self):
        return self.p.lower

    def hessian(self, z, lagrange, obj_factor):
        lam = jnp.asarray(lagrange) if self.constrained else jnp.zeros(0)
        return np.asarray(self.p.h(z, self.w, obj_factor, lam))[self.p.lower]


def solve(robot, task, M: int, limits, max_iter: int = 300, stage_cpu_s: float = STAGE_CPU_S, widths=WIDTHS) -> dict:
    """IPOPT through the continuation from the 3-4-5 path: energy, feasibility, run time.
    Each stage stops after ``max_iter`` iterations or ``stage_cpu_s`` CPU seconds.

    Raises:
      TooLarge: under limits, a dense constraint Jacobian over MAX_JACOBIAN_ENTRIES."""
    import cyipopt

    problem = jp.make_problem(robot, task, M, limits=limits)
    z = np.asarray(jp.polynomial_start(robot, task, problem))
    scale = max(float(jp.total_energy(problem, jnp.asarray(z))), 1.0)
    programs = _Programs(problem, scale)
    stages = [_Stage(programs, w) for w in widths]
    m = stages[0].constraints(z).size
    if m * problem.dim > MAX_JACOBIAN_ENTRIES:
        raise TooLarge(f"a dense constraint Jacobian of {m} x {problem.dim} = {m * problem.dim:.2g} entries")
    exact_hessian = problem.dim <= EXACT_HESSIAN_MAX_DIM
    st = stages[0]  # compile before the clock starts (every stage runs the same programs)
    st.objective(z), st.gradient(z), st.constraints(z), st.jacobian(z)
    if exact_hessian:
        st.hessian(z, np.zeros(m), 1.0)
    best, best_e, evaluations, t0 = z, np.inf, 0, time.perf_counter()
    for st in stages:
        nlp = cyipopt.Problem(n=problem.dim, m=m, problem_obj=st, lb=None, ub=None, cl=np.full(m, -np.inf), cu=np.zeros(m))
        nlp.add_option("print_level", 0)
        nlp.add_option("max_iter", max_iter)
        nlp.add_option("tol", 1e-9)
        nlp.add_option("max_cpu_time", float(stage_cpu_s))
        if not exact_hessian:
            nlp.add_option("hessian_approximation", "limited-memory")
        z, info = nlp.solve(z)
        evaluations += int(info.get("iter", 0)) if isinstance(info, dict) else 0
        e = float(jp.total_energy(problem, jnp.asarray(z)))
        within = limits == jp.limits_spec("none") or jp.feasibility(problem, z, limits).feasible  # nothing enforced: every answer counts
        if e < best_e and within:
            best, best_e = np.asarray(z), e
    run_s = time.perf_counter() - t0
    feasible = bool(np.isfinite(best_e))
    energy = best_e if feasible else float(jp.total_energy(problem, jnp.asarray(z)))
    return {"energy_J": energy, "feasible": feasible, "run_s": run_s, "compile_s": 0.0, "evaluations": evaluations, "z": best}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--task", default="paper")
    ap.add_argument("--orders", type=int, nargs="+", default=[8, 20, 50])
    ap.add_argument("--limits", nargs="+", default=["none", "default"], choices=("none", "default"))
    args = ap.parse_args()
    robot, task = jp.load_robot(), jp.load_task(args.task)
    print("| limits | M | IPOPT J | within limits | run s |\n|---|---:|---:|---|---:|")
    for lim in args.limits:
        for M in args.orders:
            try:
                r = solve(robot, task, M, jp.limits_spec(lim if lim == "none" else None))
            except TooLarge as e:
                print(f"| {lim} | {M} | not run: {e} | | |", flush=True)
                continue
            print(f"| {lim} | {M} | {r['energy_J']:.3f} | {'yes' if r['feasible'] else 'no'} | {r['run_s']:.1f} |", flush=True)


if __name__ == "__main__":
    main()
