r"""The linear rotor's modes without contact: damped natural frequencies, damping and mode
shapes at a shaft speed $\Omega$ (`FERotor.natural_frequencies`, `FERotor.mode_shapes`).

The free motion $M \ddot q + (C + \Omega G)\,\dot q + K q = 0$ in first-order form
$\dot z = A z$, $z = (q, \dot q)$,

$$A = \begin{pmatrix} 0 & I \\ -M^{-1} K & -M^{-1}(C + \Omega G) \end{pmatrix},$$

has eigenvalues $\lambda = -\zeta\omega_n + i\,\omega_d$ in complex-conjugate pairs, one
pair a mode. Each mode is reported once, by its eigenvalue with $\operatorname{Im}\lambda > 0$:
its damped natural frequency $\omega_d = \operatorname{Im}\lambda$ (rad/s), its damping
ratio $\zeta = -\operatorname{Re}\lambda / |\lambda|$, its logarithmic decrement
$2\pi\zeta/\sqrt{1 - \zeta^2}$, and its shape, the displacement half of the eigenvector.
Modes come in ascending $\omega_d$, the order of ROSS's `Rotor.run_modal` (its `Rotor._index`
sorts by $\operatorname{Im}\lambda$, then $|\lambda|$; its `wd`, `damping_ratio`, `log_dec`),
so the two compare like for like.

Left out:

- overdamped modes, which do not oscillate: real eigenvalues, and those with
  $-\operatorname{Re}\lambda \ge$ `OVERDAMPED` $\operatorname{Im}\lambda$, i.e.
  $\zeta \ge (1 + 1/\mathtt{OVERDAMPED}^2)^{-1/2}$. Damping at a node (a damped bearing, a
  damper) makes a pair of real eigenvalues, and at $\Omega \neq 0$ the gyroscopic
  coupling of $x$ and $y$ turns each such pair into a complex one with a tiny
  $\operatorname{Im}\lambda$, growing with $\Omega$: a motion that turns by
  $1/\mathtt{OVERDAMPED}$ rad or less while it decays by $e$. Kept, such a pair would be the
  lowest "frequency" of the rotor and give a spurious critical speed near 0. ROSS's
  `run_modal` keeps them (first, in its `wd` order); its synchronous analysis
  (`Rotor._eigen(synchronous=True)`) drops them with the same test and threshold, 1000,
  which is followed here;
- rigid-body modes, $|\lambda|$ below `RIGID_BODY` times the largest $|\lambda|$ (a free
  rotor's zero eigenvalues, which rounding may give a tiny imaginary part).

Whirl: at a node, $x = \operatorname{Re}(X e^{i\omega_d t})$, $y =
\operatorname{Re}(Y e^{i\omega_d t})$ turns from $x$ towards $y$ (the direction of the
shaft's rotation and of its unbalance force, forward whirl) where
$\operatorname{Im}(X \bar Y) > 0$; a mode is forward where the sum over its nodes is
positive, backward otherwise; a mode without translation (a disk's tilt alone) by its
slopes $(\beta, -\alpha)$, the direction in which the shaft's axis points. At
$\Omega = 0$ an isotropic rotor's pairs are degenerate and the direction of each is
arbitrary.

NumPy only: these are not differentiable (a `TypeError` inside `jit`, `grad` or `vmap`).
"""

from typing import NamedTuple

import numpy as np

from .._params import ParameterError, concrete_value

RIGID_BODY = 1e-6
"""$|\\lambda|$ below this times the largest $|\\lambda|$: a rigid-body mode, left out."""
PURE_TILT = 1e-12
"""A mode whose translations are below this times its largest rotation is a pure tilt."""
OVERDAMPED = 1000.0
r"""A mode with $-\operatorname{Re}\lambda \ge$ this times $\operatorname{Im}\lambda$ is
overdamped, left out (ROSS's synchronous-analysis threshold)."""
CRITICAL_RTOL = 1e-12
"""The relative width of the bracket at which a critical speed's root solve stops."""
CRITICAL_JUMP = 1e-6
"""A refined bracket whose residual stays above this times the speed holds a jump (a mode
entering or leaving the underdamped set), not a critical speed."""


class ModeShapes(NamedTuple):
    r"""The modes of a linear rotor at one speed, ascending in damped natural frequency.

    - `frequencies`: the damped natural frequencies $\omega_d$ (rad/s), shape (modes,).
    - `damping_ratios`: $\zeta = -\operatorname{Re}\lambda/|\lambda|$, shape (modes,).
    - `log_decrements`: $2\pi\zeta/\sqrt{1-\zeta^2}$, shape (modes,).
    - `shapes`: complex displacements, shape (modes, nodes, DOFs a node), each scaled so
      that its largest translation ($x$ or $y$) is 1.
    - `forward`: whether each mode whirls forward (module docstring), shape (modes,).
    """

    frequencies: np.ndarray
    damping_ratios: np.ndarray
    log_decrements: np.ndarray
    shapes: np.ndarray
    forward: np.ndarray


def _concrete(name: str, value) -> np.ndarray:
    v = concrete_value(value)
    if v is None:
        raise TypeError(
            f"FERotor modal analysis: {name} is traced (inside jit, grad or vmap); natural "
            "frequencies and mode shapes are computed with NumPy and are not differentiable"
        )
    return v


def check_speed(caller: str, speed) -> float:
    """`speed` as a finite float (rad/s), or a `ParameterError` naming it."""
    v = _concrete("speed", speed)
    if v.ndim != 0 or not np.isfinite(v):
        raise ParameterError(
            "speed", f"{caller}: speed must be one finite number (rad/s), got {speed!r}"
        )
    return float(v)


def check_speeds(caller: str, speeds) -> np.ndarray:
    """`speeds` as a 1-D increasing finite float array (rad/s) of at least two, or a
    `ParameterError` naming it."""
    v = _concrete("speeds", speeds)
    if v.ndim != 1 or v.size < 2 or not np.all(np.isfinite(v)) or np.any(np.diff(v) <= 0):
        raise ParameterError(
            "speeds",
            f"{caller}: speeds must be a 1-D array of at least two finite, increasing shaft "
            f"speeds (rad/s), got {np.shape(speeds)} values",
        )
    return v


def modal_analysis(M, K, C, G, speed, dofs_per_node: int, modes=None) -> ModeShapes:
    r"""The modes of $M \ddot q + (C + \Omega G)\dot q + K q = 0$ at $\Omega$ = `speed`
    (module docstring).

    **Arguments:**

    - `M`, `K`, `C`, `G`: the rotor's matrices (`FERotor`'s), concrete.
    - `speed`: the shaft speed $\Omega$ (rad/s).
    - `dofs_per_node`: 4 $(x, y, \alpha, \beta)$, or 2 $(x, y)$.
    - `modes`: how many of the lowest modes to return; None for all.

    **Returns:** a `ModeShapes`.
    """
    speed = check_speed("FERotor modal analysis", speed)
    M, K, C, G = (_concrete(n, a) for n, a in zip("MKCG", (M, K, C, G)))
    dofs = M.shape[0]
    lower = -np.linalg.solve(M, np.hstack([K, C + speed * G]))
    A = np.block([[np.zeros((dofs, dofs)), np.eye(dofs)], [lower]])
    values, vectors = np.linalg.eig(A)
    scale = np.max(np.abs(values)) if values.size else 0.0
    oscillating = (values.imag > 0) & (-values.real < OVERDAMPED * values.imag)
    keep = oscillating & (np.abs(values) > RIGID_BODY * scale)
    values, vectors = values[keep], vectors[:dofs, keep]
    order = np.argsort(values.imag, kind="stable")
    values, vectors = values[order], vectors[:, order]
    if modes is not None:
        if isinstance(modes, bool) or not isinstance(modes, (int, np.integer)) or modes < 1:
            raise ParameterError("modes", f"modes must be an integer >= 1 or None, got {modes!r}")
        if modes > values.size:
            raise ParameterError(
                "modes",
                f"modes must be at most {values.size} (the rotor's oscillating modes at speed "
                f"{speed:g} rad/s), got {modes}",
            )
        values, vectors = values[:modes], vectors[:, :modes]
    shapes = vectors.T.reshape(values.size, dofs // dofs_per_node, dofs_per_node)
    shapes = _normalise(shapes)
    zeta = -values.real / np.abs(values)
    return ModeShapes(
        frequencies=values.imag.copy(),
        damping_ratios=zeta,
        log_decrements=2 * np.pi * zeta / np.sqrt(1 - zeta**2),
        shapes=shapes,
        forward=_forward(shapes),
    )


def _normalise(shapes: np.ndarray) -> np.ndarray:
    """Each shape divided by its translation ($x$ or $y$) of largest modulus, or, for a
    mode without translation (`PURE_TILT`), by its rotation of largest modulus."""
    count, nodes, per_node = shapes.shape
    flat = shapes.reshape(count, nodes * per_node)  # count may be 0: no oscillating mode
    translation = np.arange(flat.shape[1]) % per_node < 2
    size = np.abs(flat) * np.where(_pure_tilt(shapes)[:, None], 1.0, translation)
    pivot = flat[np.arange(count), np.argmax(size, axis=-1)]
    return shapes / pivot[:, None, None]


def _pure_tilt(shapes: np.ndarray) -> np.ndarray:
    """Whether each shape's translations are below `PURE_TILT` of its largest rotation."""
    translation = np.max(np.abs(shapes[..., :2]), axis=(-2, -1))
    if shapes.shape[-1] < 4:
        return np.zeros(shapes.shape[0], dtype=bool)
    rotation = np.max(np.abs(shapes[..., 2:4]), axis=(-2, -1))
    return translation <= PURE_TILT * rotation


def _forward(shapes: np.ndarray) -> np.ndarray:
    r"""Whether each shape whirls forward: $\sum_k \operatorname{Im}(X_k \bar Y_k) > 0$
    over the nodes, or for a pure tilt the same of the slopes $(\beta, -\alpha)$, the
    direction in which the shaft's axis points."""
    x, y = shapes[..., 0], shapes[..., 1]
    whirl = np.sum(np.imag(x * np.conj(y)), axis=-1)
    if shapes.shape[-1] == 4:
        tilt = np.sum(np.imag(shapes[..., 3] * np.conj(-shapes[..., 2])), axis=-1)
        whirl = np.where(_pure_tilt(shapes), tilt, whirl)
    return whirl > 0


def critical_speeds(frequencies_at, speeds, modes: int) -> np.ndarray:
    r"""The speeds at which one of the `modes` lowest damped natural frequencies equals the
    shaft speed, $\omega_k(\Omega) = \Omega$ (the 1x line of a Campbell diagram).

    The $k$-th lowest frequency is a continuous function of $\Omega$ (where branches cross,
    the sorted ones touch), so each root is bracketed by the grid `speeds`, where
    $\omega_k - \Omega$ changes sign, and refined by the Illinois method to
    `CRITICAL_RTOL` of the speed. Where a mode enters or leaves the underdamped set (the
    module docstring's `OVERDAMPED`), $\omega_k$ jumps; a sign change there is no root: a
    refined bracket whose $|\omega_k - \Omega|$ stays above `CRITICAL_JUMP` times the speed
    is dropped. These are the crossings of $\omega_d$ with the 1x line, ROSS's
    `run_critical_speed(...).wd()` (it also solves $\omega_n = \Omega$, its `wn()`).

    **Arguments:**

    - `frequencies_at`: speed (rad/s) -> the ascending damped natural frequencies (rad/s).
    - `speeds`: increasing shaft speeds (rad/s), the grid that brackets the roots.
    - `modes`: how many of the lowest frequencies are searched.

    **Returns:** the critical speeds (rad/s), ascending.
    """
    s = np.asarray(speeds, dtype=np.float64)
    gap = np.stack([frequencies_at(n)[:modes] for n in s]) - s[:, None]
    roots = []
    for i, k in zip(*np.nonzero(gap[:-1] * gap[1:] <= 0)):
        if gap[i, k] == 0 and i > 0:
            continue  # a grid point on the line: counted once, from the interval before it
        root = illinois(lambda n: frequencies_at(n)[k] - n, s[i], s[i + 1])
        if abs(frequencies_at(root)[k] - root) <= CRITICAL_JUMP * max(abs(root), s[i + 1]):
            roots.append(root)
    return np.unique(np.asarray(roots, dtype=np.float64))


def illinois(f, a: float, b: float) -> float:
    """A root of `f` in [a, b], f(a) f(b) <= 0: regula falsi with the Illinois step."""
    fa, fb = f(a), f(b)
    for _ in range(100):
        if fa == 0 or abs(b - a) <= CRITICAL_RTOL * max(abs(a), abs(b)):
            break
        c = b - fb * (b - a) / (fb - fa)
        fc = f(c)
        if fc * fb < 0:
            a, fa = b, fb
        else:
            fa = fa / 2
        b, fb = c, fc
        if fb == 0:
            return b
    return a if abs(fa) < abs(fb) else b
