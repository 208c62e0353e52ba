r"""Tsitouras' 5(4) pair with its stages written out: the default solver of sweeps.

diffrax's `Tsit5` evaluates its seven stages in a loop over the rows of the Butcher
tableau (a `while_loop` with dynamic tableau indexing and a dot product over all stored
stages), which is general but is most of the per-step cost for a 4-state system: on the
CPU each loop iteration and each small kernel has a fixed dispatch cost. `UnrolledTsit5`
is the same method (diffrax's tableau and dense-output interpolation, FSAL, the same
error estimate) with the stages unrolled into straight-line code that XLA fuses into a few
kernels. Everything around the step (`diffeqsolve`'s loop, `PIDController`,
`ClipStepSizeController`, saving) is diffrax's.

**Not reverse-mode differentiable.** Values and forward-mode derivatives (`ForwardMode`,
`jax.jvp`, `jax.jacfwd`) agree with `diffrax.Tsit5` to the discretisation error. Reverse
mode (`jax.grad`, `jax.vjp`, any diffrax adjoint) raises an error naming the alternatives.
Reverse mode through an adaptive solve recomputes forward steps inside the backward pass
(`RecursiveCheckpointAdjoint` from its checkpoints), which is only right if the
recomputation reproduces the forward pass bit for bit. Straight-line stages do not: XLA
compiles the same arithmetic differently inside a different program (it contracts
`a * b + c` into fused multiply-adds within a fusion, and what fuses changes when the
backward pass keeps intermediates as residuals), so the recomputed stages round
differently. The error estimate is a difference of nearly equal stage sums, so last-bit
differences move the controller's step sizes and flip accept/reject decisions, and the
backward pass pairs the forward trajectory's cotangents with a different step sequence:
a silently wrong gradient. `diffrax.Tsit5` evaluates its stages in a loop whose body
compiles the same way in both passes. For reverse mode use `simulate`'s default solver.
"""

from typing import ClassVar

import diffrax
import equinox.internal as eqxi
import jax
import numpy as np

_TABLEAU = diffrax.Tsit5.tableau
_NO_VJP = (
    "UnrolledTsit5 cannot be differentiated in reverse mode (jax.grad, jax.vjp, "
    "RecursiveCheckpointAdjoint): its recomputed steps are not bit-identical to the forward "
    "ones, which makes the gradient wrong. Use diffrax.Tsit5() (simulate's default) for "
    "reverse mode, or adjoint=diffrax.ForwardMode() with jax.jvp/jax.jacfwd."
)


class UnrolledTsit5(diffrax.AbstractERK):
    """Tsit5 with unrolled stages; a drop-in for `diffrax.Tsit5()` in solves and forward mode.

    Fifth order with an embedded fourth-order error estimate, seven stages, FSAL, and
    diffrax's fifth-order dense output (`Tsit5`'s interpolation).
    """

    tableau: ClassVar[diffrax.ButcherTableau] = _TABLEAU
    interpolation_cls: ClassVar = diffrax.Tsit5.interpolation_cls

    def order(self, terms):
        return 5

    def init(self, terms, t0, t1, y0, args):
        """The FSAL stage at the start, `(None, f(t0, y0))`: evaluated here, once before the
        solve's loop, so that a step needs no branch for a first step (`None`: no flag)."""
        return None, terms.vf(t0, y0, args)

    def step(self, terms, t0, t1, y0, args, solver_state, made_jump):
        first_step, f0 = solver_state
        h = t1 - t0
        # As diffrax: the stored FSAL stage is invalid after a jump, and on the first step
        # of a state whose flag `first_step` says so (not `init`'s, whose stage is valid).
        # The predicate is unbatched so that a vmapped solve keeps a real branch. Without a
        # jump (`made_jump` statically False) there is no branch at all.
        stale = made_jump if first_step is None else first_step | made_jump
        if stale is not False:
            stale = eqxi.unvmap_any(stale)
            f0 = jax.lax.cond(stale, lambda: terms.vf(t0, y0, args), lambda: f0)
        # The stage derivatives f_j, with h applied once to each weighted sum (h sum_j a_j
        # f_j, equal to sum_j a_j (h f_j) but for rounding), not to each f_j: XLA
        # computes a cheap product such as h f_j again inside every later stage that
        # reads it.
        fs = [f0]
        for row, c in zip(_TABLEAU.a_lower, _TABLEAU.c):
            increment = terms.prod(_combine(row, fs), h)
            ti = t1 if c == 1 else t0 + float(c) * h
            yi = jax.tree.map(lambda a, b: a + b, y0, increment)
            fi = terms.vf(ti, yi, args)
            fs.append(fi)
        # The last row of Tsit5's tableau is its solution weights (FSAL): y1 is that stage.
        y1 = yi
        y_error = terms.prod(_combine(_TABLEAU.b_error, fs), h)
        k = jax.tree.map(lambda *leaves: jax.numpy.stack(leaves), *[terms.prod(f, h) for f in fs])
        # Any cotangent reaching the step raises (at trace time); tangents pass unchanged.
        y1, y_error, k, fi = eqxi.nondifferentiable_backward((y1, y_error, k, fi), msg=_NO_VJP)
        dense_info = {"y0": y0, "y1": y1, "k": k}
        state = (None if first_step is None else False, fi)
        return y1, y_error, dense_info, state, diffrax.RESULTS.successful


def _combine(weights: np.ndarray, ks: list):
    """sum_j weights[j] * ks[j] over the non-zero weights, in a fixed order."""
    terms = [(float(w), k) for w, k in zip(weights, ks) if w != 0]
    w, k = terms[0]
    total = jax.tree.map(lambda x: w * x, k)
    for w, k in terms[1:]:
        total = jax.tree.map(lambda s, x, w=w: s + w * x, total, k)
    return total
