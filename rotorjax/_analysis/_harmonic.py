r"""Periodic orbits by harmonic balance, and their stability by Hill's method.

A period-$k$ orbit of the forced rotor (the forcing is $2\pi$-periodic in $\tau = n t$) is
written as a truncated Fourier series of the model's whole first-order state,

$$x(\tau) = a_0 + \sum_{h=1}^{H} a_h \cos(h\tau/k) + b_h \sin(h\tau/k),$$

the unknowns $X = (a_0, a_1..a_H, b_1..b_H)$, shape $(2H+1, s)$. Substituted into
$x' = f(\tau, x)$ and projected on the same harmonics, the residual is

$$R(X) = D X - P\,f(\tau_j, E X),$$

$D$ the map from the coefficients of $x$ to those of $x'$ ($a'_h = (h/k) b_h$,
$b'_h = -(h/k) a_h$), $E$ the series evaluated at `samples` equally spaced $\tau_j$ of the
period and $P$ the discrete projection on the harmonics (alternating frequency-time, AFT:
the nonlinear force is evaluated in time, its harmonics taken by a real DFT). Newton's method solves
$R = 0$ with the Jacobian $\partial R/\partial X$ by forward-mode differentiation through
the AFT (`jax.jacfwd`), the linear solve by `lineax` (LU). Unknowns and residual are scaled
by the clearance ($Z = X/\delta$), as shooting's.

**Hill's method.** A perturbation $e^{\lambda\tau} p(\tau)$, $p$ of period $2\pi k$, of the
orbit satisfies $-\partial R/\partial X\, V = \lambda V$, V the harmonics of $p$: the
eigenvalues of $-\partial R/\partial X$ (the Hill matrix in the real basis, similar to the
complex one) are the Floquet exponents, each repeated at $\lambda + i m/k$, m = -H..H. Of
these the `state_size` whose eigenvectors are most concentrated on the central harmonic
are kept (the eigenvector criterion of Lazarus & Thomas, C. R. Mécanique 338, 2010, and
Peletan et al., Nonlinear Dyn. 72, 2013), one per class $\lambda + i m/k$; the multipliers
are $e^{2\pi k \lambda}$.

With the hard law the force's slope jumps at $r = \delta$, so its harmonics decay only
as $h^{-2}$ and harmonic balance converges slowly in H; a smooth law of the family
(`SmoothContact(width, law)`) converges much faster (docs/harmonic_balance.md).
"""

import equinox as eqx
import jax
import jax.numpy as jnp
import lineax as lx
import numpy as np
from jaxtyping import Array, Complex, Float

from .._custom_types import BoolScalar, IntScalar, Scalar, State
from .._integrate._solve import TWO_PI, simulate
from .._layout import Layout, register, scalars
from .._model._contact import AbstractContact, HardContact
from .._model._controls import set_control
from .._model._dataset import AbstractSavable
from .._model._interface import AbstractModel
from .._model._misc import check_int, check_tolerance, resolve_speed
from .._model._params import RotorParams
from .._model._rigid import as_model, each_omega_bar
from .._results import RESULTS, AbstractCodedResult
from ._periodic import refined_peak, settled_state

Coefficients = Float[Array, "coefficient state"]

# Samples per revolution of the waveform that `max_radius` is read from, as shooting's.
_SAMPLES_PER_REVOLUTION = 256
# Two Hill eigenvalues whose difference is i m / k (m a nonzero integer) to this fraction of
# the harmonic spacing 1/k are one Floquet exponent's copies (a real negative multiplier's
# exponent and its conjugate, say), of which one is kept.
_CLASS_TOL = 1e-4
# The step-length limit of Newton's method on the scaled coefficients, as shooting's: a
# step longer than about the clearance leaves where the linearisation means anything.
_MAX_STEP = 0.5
_BACKTRACKS = 6


def default_samples(harmonics: int) -> int:
    """The AFT samples a period by default: the power of two >= 4 (2H + 1)."""
    return 1 << int(np.ceil(np.log2(4 * (2 * harmonics + 1))))


def _basis(taus, period: int, harmonics: int):
    """E: the series at `taus`, shape (len(taus), 2H + 1), columns (1, cos, sin)."""
    h = jnp.arange(1, harmonics + 1, dtype=jnp.float64)
    angle = jnp.asarray(taus, dtype=jnp.float64)[:, None] * h[None, :] / period
    return jnp.concatenate([jnp.ones((angle.shape[0], 1)), jnp.cos(angle), jnp.sin(angle)], axis=1)


def _period_taus(period: int, samples: int):
    return TWO_PI * period * jnp.arange(samples, dtype=jnp.float64) / samples


def _projection(period: int, harmonics: int, samples: int):
    """P: the real DFT of `samples` equally spaced values of a period onto the H harmonics,
    shape (2H + 1, samples): exact for a series of harmonics below samples / 2."""
    basis = _basis(_period_taus(period, samples), period, harmonics)
    weights = jnp.concatenate([jnp.ones(1), jnp.full(2 * harmonics, 2.0)]) / samples
    return weights[:, None] * basis.T


def _derivative(period: int, harmonics: int):
    """D: the coefficients of x' from those of x, shape (2H + 1, 2H + 1)."""
    w = jnp.diag(jnp.arange(1, harmonics + 1, dtype=jnp.float64) / period)
    zero = jnp.zeros((harmonics, harmonics))
    top = jnp.zeros((1, 2 * harmonics + 1))
    cos_rows = jnp.concatenate([jnp.zeros((harmonics, 1)), zero, w], axis=1)
    sin_rows = jnp.concatenate([jnp.zeros((harmonics, 1)), -w, zero], axis=1)
    return jnp.concatenate([top, cos_rows, sin_rows], axis=0)


def _field_samples(model: AbstractModel, contact, speed, x, taus):
    field = model.vector_field(contact, speed, False)
    return jax.vmap(lambda tau, state: field(tau, state, None))(taus, x)


def balance_residual(model: AbstractModel, speed, contact, z, period: int, samples: int, scale):
    r"""The harmonic balance residual $R(X)/\delta_s = D Z - P f(\tau_j, E Z \delta_s)
    /\delta_s$ of the scaled coefficients $Z = X/\delta_s$ (shape (2H + 1, s), H read off
    it) of `model` at `speed` (rad/s) under `contact`, by AFT on `samples` points a period
    of `period` revolutions; `scale`: $\delta_s$ (m), the clearance the unknowns are
    scaled by (traceable: `identify` differentiates it in the model's parameters)."""
    harmonics = (z.shape[0] - 1) // 2
    taus = _period_taus(period, samples)
    x = _basis(taus, period, harmonics) @ z * scale
    f = _field_samples(model, contact, speed, x, taus)
    return _derivative(period, harmonics) @ z - _projection(period, harmonics, samples) @ f / scale


def _field_jacobians(model: AbstractModel, speed, contact, z, period: int, samples: int, scale):
    """The field's Jacobians $A_j = \\partial f/\\partial x$ at the AFT samples of the scaled
    coefficients `z`, shape (samples, s, s)."""
    harmonics = (z.shape[0] - 1) // 2
    taus = _period_taus(period, samples)
    x = _basis(taus, period, harmonics) @ z * scale
    field = model.vector_field(contact, speed, False)
    return jax.vmap(jax.jacfwd(lambda tau, state: field(tau, state, None), argnums=1))(taus, x)


def _convolution(a, harmonics: int, samples: int):
    r"""The matrix of the AFT product $c \mapsto P(a_j\,(Ec)_j)$ over flattened real
    coefficients, for samples `a` of shape (samples, d1, d2): shape ((2H + 1) d1,
    (2H + 1) d2). Its harmonics are a discrete convolution, $\widehat{(ac)}_h = \sum_{h'}
    \hat a_{h - h'} c_{h'}$ (indices modulo `samples`, exact), $\hat a$ by one FFT, between
    the real-complex changes of basis."""
    spectrum = jnp.fft.fft(a, axis=0) / samples  # \hat a_m, (samples, d1, d2)
    rows = jnp.arange(0, harmonics + 1)
    cols = jnp.arange(1, harmonics + 1)

    def block(shift):  # \hat a_{h - shift} for the rows h = 0..H: (H + 1, ..., d1, d2)
        return spectrum[jnp.mod(rows[:, None] - shift[None, :], samples)]

    plus, minus = block(cols), block(-cols)
    # Columns: the real unknowns a_0, a_h' (c_{+-h'} = a_h'/2), b_h' (c_{+-h'} = -+ i b_h'/2).
    columns = jnp.concatenate(
        [block(jnp.zeros(1, dtype=int)), 0.5 * (plus + minus), 0.5j * (minus - plus)], axis=1
    )
    # Rows: a_0 = Re f_0, a_h = 2 Re f_h, b_h = -2 Im f_h.
    part = jnp.concatenate(
        [columns[:1].real, 2.0 * columns[1:].real, -2.0 * columns[1:].imag], axis=0
    )
    count = 2 * harmonics + 1
    return jnp.reshape(jnp.transpose(part, (0, 2, 1, 3)), (count * a.shape[1], count * a.shape[2]))


def balance_jacobian(model: AbstractModel, speed, contact, z, period: int, samples: int, scale):
    r"""$\partial R/\partial Z$ of `balance_residual` (same arguments) as a matrix over the
    flattened Z, from the field's Jacobian $A_j = \partial f/\partial x$ at the samples
    alone ($s$ tangents, not $(2H + 1)s$): $\partial R/\partial Z = D \otimes I -
    C[A]$, $C[A]$ the AFT product's matrix (`_convolution`)."""
    harmonics = (z.shape[0] - 1) // 2
    a = jax.lax.optimization_barrier(  # computed once (`low_rank_solve`)
        _field_jacobians(model, speed, contact, z, period, samples, scale)
    )
    size = z.shape[1]
    return jnp.kron(_derivative(period, harmonics), jnp.eye(size)) - _convolution(
        a, harmonics, samples
    )


# A sample Jacobians' variation is of rank `width` when what it leaves out is at most this
# fraction of it (Frobenius norms; round-off leaves about 1e-12).
LOW_RANK_TOL = 1e-10


def low_rank_solve(
    model: AbstractModel, speed, contact, z, period: int, samples: int, scale, rhs, width: int
):
    r"""Solve $\partial R/\partial Z\, Y = $ `rhs` ((2H + 1) s rows, any columns) without
    forming or factorising the ((2H + 1) s)-square matrix, where the nonlinear forces act
    through few coordinates (a rub: the force's two directions, from its node's
    displacement).

    The sample Jacobians split as $A_j = \bar A + U G_j V^T$: $\bar A$ their mean, $U$,
    $V$ the leading `width` left and right singular vectors of the deviations $A_j - \bar
    A$ stacked side by side and one above the other (the eigenvectors of $\sum_j \Delta_j
    \Delta_j^T$ and $\sum_j \Delta_j^T\Delta_j$, $\Delta_j = A_j - \bar A$), $G_j = U^T
    \Delta_j V$. Then
    $\partial R/\partial Z = M - \mathcal{U} Q \mathcal{V}^T$: $M = D\otimes I - I
    \otimes\bar A$, one $2s$ block a harmonic; $Q = C[G]$ ((2H + 1) `width` square,
    `_convolution`); $\mathcal U = I \otimes U$, $\mathcal V = I\otimes V$. By
    Woodbury's identity,

    $$Y = M^{-1}B + M^{-1}\mathcal U\,(I - Q W)^{-1} Q\,\mathcal V^T M^{-1} B,
    \qquad W = \mathcal V^T M^{-1} \mathcal U,$$

    exact when the deviations have rank <= `width` (`captured`: what the split leaves out,
    $\|\Delta_j - U G_j V^T\|_F$ over all j, is at most `LOW_RANK_TOL` of $\|\Delta_j\|_F$;
    else the caller solves the dense system, `balance_jacobian`).

    **Returns:** (Y, shape of `rhs`; captured; whether Y is finite)."""
    # Computed once: fused into each of its consumers, XLA would evaluate it again in each.
    a = jax.lax.optimization_barrier(
        _field_jacobians(model, speed, contact, z, period, samples, scale)
    )
    return _low_rank_solve(a, period, (z.shape[0] - 1) // 2, samples, rhs, width)


def _low_rank_solve(a, period: int, harmonics: int, samples: int, rhs, width: int):
    """`low_rank_solve` from the sample Jacobians `a` (samples, s, s)."""
    size = a.shape[1]
    mean = jnp.mean(a, axis=0)
    d = jax.lax.optimization_barrier(a - mean)
    # The leading singular vectors from the Gram matrices' eigenvectors (eigh, ascending);
    # whether they capture the deviations, from what they leave out, computed directly.
    u = jnp.linalg.eigh(jnp.einsum("jik,jlk->il", d, d))[1][:, ::-1][:, :width]
    v = jnp.linalg.eigh(jnp.einsum("jki,jkl->il", d, d))[1][:, ::-1][:, :width]
    g = jnp.einsum("ik,jil,lm->jkm", u, d, v)  # U^T (A_j - mean) V, (samples, w, w)
    rest = d - jnp.einsum("ik,jkm,lm->jil", u, g, v)
    captured = jnp.sqrt(jnp.sum(rest**2)) <= LOW_RANK_TOL * jnp.sqrt(jnp.sum(d**2))
    q = _convolution(g, harmonics, samples)
    # M's blocks: -mean for a_0; [[-mean, w I], [-w I, -mean]] on (a_h, b_h), w = h/k.
    eye = jnp.eye(size)
    w = jnp.arange(1, harmonics + 1, dtype=jnp.float64)[:, None, None] / period
    pairs = jnp.concatenate(
        [
            jnp.concatenate([jnp.broadcast_to(-mean, (harmonics, size, size)), w * eye], axis=2),
            jnp.concatenate([-w * eye, jnp.broadcast_to(-mean, (harmonics, size, size))], axis=2),
        ],
        axis=1,
    )
    inverse0 = jnp.linalg.inv(-mean)
    inverses = jnp.linalg.inv(pairs)  # (H, 2s, 2s)

    def m_solve(y):  # M^{-1} y, y (2H + 1, s, m)
        pair = jnp.concatenate([y[1 : harmonics + 1], y[harmonics + 1 :]], axis=1)
        out = inverses @ pair
        return jnp.concatenate([(inverse0 @ y[0])[None], out[:, :size], out[:, size:]], axis=0)

    # W block by block: V^T M_0^{-1} U, and [V 0; 0 V]^T M_h^{-1} [U 0; 0 U] on each pair.
    zero = jnp.zeros((size, width))
    u2 = jnp.concatenate([jnp.concatenate([u, zero], 1), jnp.concatenate([zero, u], 1)], 0)
    v2 = jnp.concatenate([jnp.concatenate([v, zero], 1), jnp.concatenate([zero, v], 1)], 0)
    w0 = v.T @ inverse0 @ u
    wp = jnp.einsum("ik,hil,lm->hkm", v2, inverses, u2)  # (H, 2w, 2w)
    count = 2 * harmonics + 1
    ia = jnp.arange(1, harmonics + 1)
    ib = ia + harmonics
    big = jnp.zeros((count, width, count, width)).at[0, :, 0, :].set(w0)
    big = big.at[ia, :, ia, :].set(wp[:, :width, :width])
    big = big.at[ia, :, ib, :].set(wp[:, :width, width:])
    big = big.at[ib, :, ia, :].set(wp[:, width:, :width])
    big = big.at[ib, :, ib, :].set(wp[:, width:, width:])
    capacitance = jnp.eye(count * width) - q @ jnp.reshape(big, (count * width, count * width))

    shape = jnp.shape(rhs)
    b = jnp.reshape(rhs, (count, size, -1))
    y0 = m_solve(b)
    t = jnp.reshape(jnp.einsum("sk,csm->ckm", v, y0), (count * width, -1))
    correction = jnp.linalg.solve(capacitance, q @ t)
    y = y0 + m_solve(jnp.einsum("sk,ckm->csm", u, jnp.reshape(correction, (count, width, -1))))
    return jnp.reshape(y, shape), captured, jnp.all(jnp.isfinite(y))


def _residual(z, value, model, speed, name, contact, period: int, harmonics: int, samples: int):
    """R(Z)/delta at control value `value` (scaled coefficients Z, shape (2H + 1, s))."""
    model, speed = set_control(model, speed, name, value)
    return balance_residual(model, speed, contact, z, period, samples, model.clearance)


@eqx.filter_jit
def _linearised_balance(
    z, value, model, speed, name, contact, period: int, harmonics: int, samples: int
):
    r"""$R(Z)$ at control value `value`, its Jacobians $\partial R/\partial Z$ (as a matrix
    over the flattened Z) and $\partial R/\partial$`value` by forward-mode autodiff through
    the AFT, the Newton step $-(\partial R/\partial Z)^{-1} R$ (lineax LU) and whether all
    are finite.

    One compiled kernel per (model structure, H, samples), speed and values traced: what
    Newton's method here and a continuation's corrector evaluate."""

    def residual(z, value):
        r = _residual(z, value, model, speed, name, contact, period, harmonics, samples)
        return r, r

    (jac_z, jac_value), r = jax.jacfwd(residual, argnums=(0, 1), has_aux=True)(z, value)
    size = r.size
    matrix = jnp.reshape(jac_z, (size, size))
    solution = lx.linear_solve(lx.MatrixLinearOperator(matrix), -jnp.ravel(r), lx.LU(), throw=False)
    step = jnp.reshape(solution.value, r.shape)
    ok = (
        (solution.result == lx.RESULTS.successful)
        & jnp.all(jnp.isfinite(matrix))
        & jnp.all(jnp.isfinite(step))
        & jnp.all(jnp.isfinite(jac_value))
    )
    return r, matrix, jnp.reshape(jac_value, r.shape), step, ok


@eqx.filter_jit
def _orbit_summary(z, value, model, speed, name, contact, period: int, harmonics: int):
    """Of the scaled coefficients `z`: the Poincaré points (period, s) in m, the largest
    $r/\\delta$ at the rub node (256 samples a revolution, refined by a parabola), whether
    any sample lies beyond a divergence bound, the truncation error: the largest
    harmonic $H+1..2H$ of $f(x(\\tau))/\\delta$, by AFT on `default_samples(2H)` points, and
    the $r/\\delta$ samples (from $\\tau = 0$)."""
    model, speed = set_control(model, speed, name, value)
    delta = model.clearance
    x = z * delta
    poincare = _basis(TWO_PI * jnp.arange(period), period, harmonics) @ x
    n = _SAMPLES_PER_REVOLUTION * period
    dense = _basis(_period_taus(period, n), period, harmonics) @ x
    rub = model.contact_output(dense) / delta
    r = jnp.hypot(rub[:, 0], rub[:, 2])
    peak = refined_peak(r)
    beyond = jnp.any(model.beyond_bounds(dense))
    samples = default_samples(2 * harmonics)
    taus = _period_taus(period, samples)
    f = _field_samples(model, contact, speed, _basis(taus, period, harmonics) @ x, taus)
    upper = _projection(period, 2 * harmonics, samples) @ f / delta
    left_out = jnp.concatenate(
        [upper[1 + harmonics : 1 + 2 * harmonics], upper[1 + 3 * harmonics :]], axis=0
    )
    return poincare, peak, beyond, jnp.max(jnp.abs(left_out)), r


def series(coefficients, tau, period: int):
    """The Fourier series of `coefficients` (2H + 1, s) of period $2\\pi$`period` at `tau`
    (any shape), shape `tau.shape + (s,)`."""
    coefficients = jnp.asarray(coefficients)
    harmonics = (coefficients.shape[-2] - 1) // 2
    tau = jnp.asarray(tau, dtype=jnp.float64)
    basis = _basis(jnp.ravel(tau), period, harmonics)
    return jnp.reshape(basis @ coefficients, tau.shape + coefficients.shape[-1:])


def coefficients_of(waveform, period: int, harmonics: int):
    """The first `harmonics` harmonics (2H + 1, s) of `waveform` (N, s), the state at N
    equally spaced $\\tau$ of one period from $\\tau = 0$ (N > 2H)."""
    waveform = jnp.asarray(waveform)
    return _projection(period, harmonics, waveform.shape[0]) @ waveform


def hill_exponents(jacobian, state_size: int, period: int, harmonics: int):
    """The `state_size` Floquet exponents (in $\\tau$) among the eigenvalues of
    -`jacobian` (the Hill matrix, $\\partial R/\\partial X$ over the flattened (2H + 1, s)
    coefficients), numpy: those whose eigenvectors put most weight
    $|c_0|^2 / \\sum_h |c_h|^2$ on the central harmonic, one per class $\\lambda + i m/k$."""
    values, vectors = np.linalg.eig(-np.asarray(jacobian))
    v = vectors.reshape(2 * harmonics + 1, state_size, -1)
    central = np.sum(np.abs(v[0]) ** 2, axis=0)
    # |c_h|^2 + |c_-h|^2 = (|a_h|^2 + |b_h|^2) / 2 for c_{+-h} = (a_h -+ i b_h) / 2.
    others = 0.5 * np.sum(np.abs(v[1:]) ** 2, axis=(0, 1))
    weight = central / (central + others)
    order = np.argsort(-weight, kind="stable")
    chosen: list[int] = []
    for index in order:
        shifts = [(values[index] - values[kept]) * period / 1j for kept in chosen]
        if any(abs(s - round(s.real)) < _CLASS_TOL and round(s.real) != 0 for s in shifts):
            continue
        chosen.append(index)
        if len(chosen) == state_size:
            break
    # Should the class rule leave too few (a badly truncated matrix), fill by weight alone.
    chosen += [i for i in order if i not in chosen][: state_size - len(chosen)]
    exponents = values[np.asarray(chosen)].astype(complex)
    multipliers = np.exp(TWO_PI * period * exponents)
    order = np.argsort(-np.abs(multipliers), kind="stable")
    return exponents[order], multipliers[order]


class HarmonicOrbit(AbstractCodedResult, AbstractSavable):
    r"""A periodic orbit of the rotor by harmonic balance, with its Hill stability.

    **Fields:**

    - `params`, `speed`: the `RotorParams` (or model) and shaft speed $n$ (rad/s).
    - `coefficients`: the Fourier coefficients of the whole state, shape `(2H + 1, s)`, rows
      $(a_0, a_1..a_H, b_1..b_H)$ of $x(\tau) = a_0 + \sum_h a_h\cos(h\tau/k) +
      b_h\sin(h\tau/k)$, in the units of `simulate`'s state (m, primes $d/d\tau$); s =
      `state_size` (a reduced `FERotor`'s modal coordinates).
    - `state`: $x(0)$, shape `(s,)`: `PeriodicOrbit.state`'s meaning.
    - `poincare`: $x(2\pi j)$, j = 0..period-1, shape `(period, s)`.
    - `multipliers`: the Floquet multipliers $e^{2\pi k\lambda}$ from Hill's method
      (complex, (s,)), sorted by decreasing modulus; `exponents`: the $\lambda$ (in
      $\tau$, defined modulo $i/k$), in the same order.
    - `max_radius`: $\max r/\delta$ at the rub node over the series (256 samples a
      revolution, refined by a parabola).
    - `residual`: $\max|R|/\delta$ at the solution.
    - `truncation_error`: what the truncation leaves out, $\max|P_{H+1..2H} f(x(\tau))|
      /\delta$: the residual the next H harmonics would carry (the harmonics of the field
      along the orbit that no coefficient balances).
    - `success`, `result`: Newton's method converged (and the orbit is within the
      divergence bound), and a code that `reason` explains; a failed orbit's data are NaN.
    - `num_newton_steps`: Newton iterations taken.
    - `period`: k; `harmonics`: H; `samples`: the AFT samples a period; `contact`: the law.
    """

    params: RotorParams
    speed: Scalar
    coefficients: Coefficients
    state: State
    poincare: Float[Array, "period state"]
    multipliers: Complex[Array, " state"]
    exponents: Complex[Array, " state"]
    max_radius: Scalar
    residual: Scalar
    truncation_error: Scalar
    success: BoolScalar
    result: IntScalar
    num_newton_steps: IntScalar
    period: int = eqx.field(static=True)
    harmonics: int = eqx.field(static=True)
    samples: int = eqx.field(static=True)
    contact: AbstractContact = HardContact()

    @property
    def stable(self) -> BoolScalar:
        """All Floquet multipliers strictly inside the unit circle (linearly stable)."""
        return self.success & (jnp.max(jnp.abs(self.multipliers), axis=-1) < 1.0)

    @property
    def speed_ratio(self) -> Scalar:
        r"""$n / \bar\omega_n$, each member's against its own model's $\bar\omega_n$ when
        the result is batched (`jax.vmap`)."""
        return self.speed / each_omega_bar(self.params, jnp.shape(self.speed))

    def waveform(self, tau) -> State:
        r"""The whole state $x(\tau)$ of the series at `tau` (rad, any shape), shape
        `tau.shape + (s,)`, in m (primes $d/d\tau$)."""
        return series(self.coefficients, tau, self.period)

    outcomes = (
        RESULTS.successful,
        RESULTS.balance_failed,
        RESULTS.guess_failed,
        RESULTS.diverged,
    )
    failure = "no harmonic balance orbit found"

    def detail(self) -> str:
        return f" (residual {np.asarray(self.residual)} of the clearance)"


register(
    HarmonicOrbit,
    Layout(
        dims={
            **scalars(
                "params",
                "speed",
                "max_radius",
                "residual",
                "truncation_error",
                "success",
                "result",
                "num_newton_steps",
            ),
            "coefficients": ("coefficient", "component"),
            "state": ("component",),
            "poincare": ("revolution", "component"),
            "multipliers": ("multiplier",),
            "exponents": ("multiplier",),
        },
        states=("state", "poincare", "coefficients"),
        units={
            "coefficients": "m",
            "state": "m",
            "poincare": "m",
            "speed": "rad/s",
            "multipliers": "1",
            "exponents": "1",
            "max_radius": "1",
            "residual": "1",
            "truncation_error": "1",
        },
        long_names={
            "coefficients": "Fourier coefficients (a_0, a_1..a_H, b_1..b_H) of the state",
            "state": "state at tau = 0",
            "multipliers": "Floquet multipliers (Hill's method)",
            "exponents": "Floquet exponents in tau (Hill's method)",
            "max_radius": "max r / delta",
            "residual": "max |R| / delta",
            "truncation_error": "max |harmonics H+1..2H of f(x)| / delta",
        },
    ),
)


class BalanceSetup(eqx.Module):
    """Everything that fixes the harmonic balance residual but the coefficients and the
    control value: a continuation varies `name`'s value through the same kernel."""

    model: AbstractModel
    speed: Scalar
    contact: AbstractContact
    name: str | None = eqx.field(static=True)
    period: int = eqx.field(static=True)
    harmonics: int = eqx.field(static=True)
    samples: int = eqx.field(static=True)

    def _args(self, value):
        value = jnp.asarray(0.0 if value is None else value, dtype=jnp.float64)
        return (value, self.model, self.speed, self.name, self.contact, self.period)

    def linearise(self, z, value=None):
        """(R, dR/dZ, dR/dvalue, Newton step, ok), numpy, of the scaled coefficients z."""
        out = _linearised_balance(jnp.asarray(z), *self._args(value), self.harmonics, self.samples)
        r, jz, jv, step, ok = out
        return np.asarray(r), np.asarray(jz), np.asarray(jv), np.asarray(step), bool(ok)

    def summary(self, z, value=None):
        """(Poincaré points in m, max r/delta, beyond a bound, truncation error, the r/delta
        samples at the rub node), numpy."""
        pts, peak, beyond, truncation, r = _orbit_summary(
            jnp.asarray(z), *self._args(value), self.harmonics
        )
        return np.asarray(pts), float(peak), bool(beyond), float(truncation), np.asarray(r)

    def at(self, value):
        """(model, speed) at control value `value`."""
        if value is None:
            return self.model, self.speed
        return set_control(self.model, self.speed, self.name, jnp.asarray(value))


def _newton(setup: BalanceSetup, z, value, tol: float, max_iterations: int):
    """Newton's method on $R(Z) = 0$ at fixed control value, its step limited to
    `_MAX_STEP` (scaled) and halved (up to `_BACKTRACKS` times) until $|R|_2$ decreases:
    the hard law's Jacobian jumps where a sample crosses the clearance, and a full step
    can overshoot there.

    **Returns:** (z, dR/dZ, residual, converged, iterations), numpy."""
    z = np.asarray(z, dtype=np.float64)
    current = setup.linearise(z, value)
    for iteration in range(max_iterations + 1):
        r, jz, _, step, ok = current
        residual = float(np.max(np.abs(r)))
        if not np.isfinite(residual):
            return z, jz, residual, False, iteration
        if residual <= tol:
            return z, jz, residual, True, iteration
        if iteration == max_iterations or not ok:
            break
        size = float(np.max(np.abs(step)))
        if size > _MAX_STEP:
            step = step * (_MAX_STEP / size)
        norm = float(np.linalg.norm(r))
        for halving in range(_BACKTRACKS + 1):
            current = setup.linearise(z + step, value)
            if float(np.linalg.norm(current[0])) < norm or halving == _BACKTRACKS:
                break
            step = 0.5 * step
        z = z + step
    return z, jz, residual, False, iteration


def _start(setup: BalanceSetup, x0, settle: int):
    """The scaled starting coefficients: from `x0` (a state at tau = 0, m) or a settled
    simulation of `settle` revolutions, the harmonics of one period simulated from it;
    with neither (settle = 0) the response linearised about the zero state (one full
    Newton step from zero coefficients: the contact-free linear response where the zero
    state is clear of contact). None when the simulation failed."""
    model, speed, period, harmonics = setup.model, setup.speed, setup.period, setup.harmonics
    size = model.state_size
    if x0 is None and settle == 0:
        zero = np.zeros((2 * harmonics + 1, size))
        _, _, _, step, ok = setup.linearise(zero)
        return step if ok else None
    if x0 is None:
        x0 = settled_state(model, speed, period, setup.contact, settle)
        if x0 is None:
            return None
    return simulated_coefficients(model, speed, x0, period, harmonics, setup.contact)


def simulated_coefficients(model: AbstractModel, speed, x0, period: int, harmonics: int, contact):
    """The scaled coefficients (2H + 1, s) of `period` revolutions simulated from the state
    `x0` (m) at $\tau = 0$: a start for Newton's method on the orbit through `x0`. None
    when the simulation failed."""
    # A power of two a revolution, at least 2H + 2 a period: no harmonic kept is aliased.
    per_revolution = 1 << int(np.ceil(np.log2(max(128, (2 * harmonics + 2) / period))))
    response = simulate(
        model,
        speed=speed,
        revolutions=period,
        keep=period,
        samples_per_revolution=per_revolution,
        x0=x0,
        contact=contact,
    )
    states = response.waveform if model.output_is_state else response.states
    if not bool(response.success) or not np.all(np.isfinite(np.asarray(states))):
        return None
    return np.asarray(coefficients_of(states, period, harmonics)) / float(model.clearance)


def _make_orbit(setup: BalanceSetup, z, value, jacobian, residual, converged, iterations, code):
    model, speed = setup.at(value)
    size, period, harmonics = model.state_size, setup.period, setup.harmonics
    delta = float(model.clearance)
    outcome = RESULTS.successful if converged else code
    if converged:
        points, peak, beyond, truncation, _ = setup.summary(z, value)
        if beyond:
            outcome = RESULTS.diverged
    success = outcome is RESULTS.successful
    if success:
        exponents, multipliers = hill_exponents(jacobian, size, period, harmonics)
    else:
        points = np.full((period, size), np.nan)
        exponents = multipliers = np.full(size, np.nan, dtype=complex)
        peak = truncation = np.nan
        z = np.full((2 * harmonics + 1, size), np.nan)
    coefficients = z * delta
    return HarmonicOrbit(
        params=model.public,
        speed=jnp.asarray(speed),
        coefficients=jnp.asarray(coefficients),
        state=jnp.asarray(np.asarray(series(coefficients, 0.0, period))),
        poincare=jnp.asarray(points),
        multipliers=jnp.asarray(multipliers),
        exponents=jnp.asarray(exponents),
        max_radius=jnp.asarray(peak),
        residual=jnp.asarray(residual),
        truncation_error=jnp.asarray(truncation),
        success=jnp.asarray(success),
        result=jnp.asarray(HarmonicOrbit.code(outcome)),
        num_newton_steps=jnp.asarray(iterations),
        period=period,
        harmonics=harmonics,
        samples=setup.samples,
        contact=setup.contact,
    )


def harmonic_balance(
    params: RotorParams | AbstractModel,
    speed_ratio=None,
    *,
    speed=None,
    period: int = 1,
    harmonics: int = 10,
    samples: int | None = None,
    x0: State | None = None,
    contact: AbstractContact = HardContact(),
    newton_tol=1e-10,
    max_newton_steps: int = 40,
    settle: int = 300,
) -> HarmonicOrbit:
    r"""Find a period-`period` orbit by harmonic balance, its stability by Hill's method.

    Solves $R(X) = D X - P f(\tau_j, E X) = 0$ for the Fourier coefficients $X$ of the
    model's whole state (module docstring: `rotorjax._analysis._harmonic`) by Newton's
    method, the Jacobian by forward-mode autodiff through the AFT; the Floquet exponents
    are the eigenvalues of $-\partial R/\partial X$ chosen by their eigenvectors'
    concentration on the central harmonic.

    **Arguments:**

    - `params`: the `RotorParams`, or any model (an `FERotor`, reduced or not: the
      unknowns then have its integrated state's size, `state_size`).
    - `speed_ratio`: shaft speed as $n/\bar\omega_n$; or `speed`: $n$ in rad/s. Exactly one.
    - `period`: k, the revolutions after which the orbit repeats (2 for a period-2
      sub-harmonic orbit: harmonics of $\tau/2$).
    - `harmonics`: H >= 1, the harmonics of $\tau/k$ kept. With the hard law the error
      falls slowly in H (the force's kink); a smooth law converges faster.
    - `samples`: the AFT's samples a period, >= 2H + 1 (None: `default_samples(H)`, the
      power of two >= 4 (2H + 1), enough to keep the field's harmonics up to about 4H from
      aliasing onto the balanced ones).
    - `x0`: a state at $\tau = 0$ (m, primes $d/d\tau$; an `FERotor`'s whole state) to
      start from: the harmonics of one period simulated from it are the first guess. None:
      from a simulation of `settle` revolutions (`settled_state`, as `periodic_orbit`);
      with `settle=0`, from the response linearised about the zero state (the linear
      unbalance response where that is clear of contact).
    - `contact`: the contact law (any of the family; `SmoothContact(width, law)` for fast
      convergence in H).
    - `newton_tol`: Newton's tolerance on $\max|R|/\delta$.
    - `max_newton_steps`: Newton iterations at most.
    - `settle`: revolutions of the simulation behind the default guess (0: the linear
      response).

    **Returns:** a `HarmonicOrbit`. A failed search (Newton not converging, a singular
    Jacobian, a failed simulation behind the guess, an orbit beyond the divergence bound)
    has `success=False`, a `reason` and NaN data; `.check()` raises instead.

    **Raises:** `ValueError`/`TypeError` naming the argument and its range for bad
    arguments (harmonics < 1, samples < 2H + 1, period < 1, a wrong x0), before any work.

    Compiled once per (model structure, period, harmonics, samples, contact type); the
    speed and the model's values are traced.
    """
    caller = "harmonic_balance"
    model = as_model(params, caller)
    size = model.state_size
    period = check_int(caller, "period", period)
    harmonics = check_int(caller, "harmonics", harmonics)
    samples = default_samples(harmonics) if samples is None else samples
    samples = check_int(caller, "samples", samples, 2 * harmonics + 1)
    max_newton_steps = check_int(caller, "max_newton_steps", max_newton_steps, 0)
    settle = check_int(caller, "settle", settle, 0)
    check_tolerance(caller, "newton_tol", newton_tol, 1.0)
    if not isinstance(contact, AbstractContact):
        raise TypeError(
            f"{caller}: contact must be a contact law (an AbstractContact), "
            f"got {type(contact).__name__}"
        )
    n = resolve_speed(model, speed_ratio, speed, caller)
    if x0 is not None:
        x0 = jnp.asarray(x0, dtype=jnp.float64)
        if x0.shape != (size,) or not np.all(np.isfinite(np.asarray(x0))):
            raise ValueError(
                f"{caller}: x0 must be a finite state {model.state_text} of shape ({size},), "
                f"got {x0!r}"
            )
    n = jnp.asarray(n, dtype=jnp.float64)
    setup = BalanceSetup(model, n, contact, None, period, harmonics, samples)
    z0 = _start(setup, x0, settle)
    if z0 is None:
        nan = np.full((2 * harmonics + 1, size), np.nan)
        return _make_orbit(setup, nan, None, None, np.nan, False, 0, RESULTS.guess_failed)
    z, jacobian, residual, converged, iterations = _newton(
        setup, z0, None, newton_tol, max_newton_steps
    )
    return _make_orbit(
        setup, z, None, jacobian, residual, converged, iterations, RESULTS.balance_failed
    )
