r"""Reading real proximity-probe records: probe geometry, units, keyphasor, resampling.

Pure NumPy; `Orbit.from_csv` and `Orbit.from_arrays` (in `_orbit.py`) are built on it.

**Geometry.** Axes as in the model: x horizontal, y up (gravity along $-y$). A probe at
angle $\theta$ (degrees, counter-clockwise from $+x$) reads the displacement component
along the unit vector toward it, $s = x\cos\theta + y\sin\theta$ (positive toward the
probe). Two non-parallel probes $\theta_1, \theta_2$ give $(x, y)$ by solving

$$\begin{pmatrix}\cos\theta_1 & \sin\theta_1\\ \cos\theta_2 & \sin\theta_2\end{pmatrix}
\begin{pmatrix}x\\ y\end{pmatrix} = \begin{pmatrix}s_1\\ s_2\end{pmatrix},$$

whose determinant is $\sin(\theta_2 - \theta_1)$: probe noise is amplified by
$1/|\sin(\theta_2-\theta_1)|$, and probes closer than `MIN_PROBE_ANGLE` to parallel are
refused.

**Keyphasor.** A column nonzero on the samples of a once-per-revolution pulse. A rising
edge (a nonzero sample after a zero one; a record that starts inside a pulse does not
count that pulse) happened somewhere in the sampling interval before its first nonzero
sample, so it is dated at that interval's middle (unbiased for a pulse unrelated to the
sampling clock, error at most half a sampling interval). The pulse times are fitted by a
straight line $t_k = t_0 + kT$ (least squares over all pulses): the shaft period $T$ and
the first pulse's time $t_0$ come out far more accurate than any single edge (their
quantisation errors dither from pulse to pulse when the revolution is not a whole number
of samples). Speed $n = 2\pi/T$. A record whose speed varies is refused: each pulse's
deviation from the line, beyond the one sampling interval quantisation allows, must stay
within `SPEED_TOLERANCE` of a period.

**Time reference.** Time is re-referenced so that the (fitted) first pulse is $t = 0$.
The samples before it are kept, with negative times: the model needs $\tau = nt$ only up
to a whole number of revolutions, and nothing of the record is thrown away.
"""

import math

import numpy as np

# Displacement units -> metres.
UNITS = {"m": 1.0, "mm": 1e-3, "um": 1e-6, "µm": 1e-6, "mil": 25.4e-6}
# Two probes closer than this to parallel (degrees) are refused.
MIN_PROBE_ANGLE = 5.0
# The speed of a keyphasor record may vary by this fraction of a period (pulse-to-line
# deviation, after one sampling interval of quantisation is allowed for).
SPEED_TOLERANCE = 0.01


def unit_scale(caller: str, units) -> float:
    """Metres per unit of `units` ("m", "mm", "um", "mil")."""
    if not isinstance(units, str) or units not in UNITS:
        raise ValueError(
            f"{caller}: units must be one of 'm', 'mm', 'um', 'mil' (the displacement "
            f"columns' unit), got {units!r}"
        )
    return UNITS[units]


def check_probes(caller: str, probes) -> dict:
    """The probe mapping name -> angle (degrees), checked; default `{"x": 0, "y": 90}`."""
    if probes is None:
        return {"x": 0.0, "y": 90.0}
    if isinstance(probes, str) or not hasattr(probes, "items"):
        raise TypeError(
            f"{caller}: probes must be a mapping column name -> probe angle in degrees, "
            f"e.g. {{'a_um': 45, 'b_um': 135}}, got {probes!r}"
        )
    probes = dict(probes)
    if len(probes) != 2:
        raise ValueError(f"{caller}: probes must name exactly two columns, got {list(probes)}")
    out = {}
    for name, angle in probes.items():
        if not isinstance(name, str):
            raise TypeError(f"{caller}: probe column names must be strings, got {name!r}")
        if isinstance(angle, bool) or not isinstance(angle, (int, float, np.floating, np.integer)):
            raise TypeError(f"{caller}: the angle of probe {name!r} must be a number (degrees)")
        if not math.isfinite(angle):
            raise ValueError(f"{caller}: the angle of probe {name!r} must be finite, got {angle}")
        out[name] = float(angle)
    a, b = out.values()
    separation = abs(math.degrees(math.asin(min(1.0, abs(math.sin(math.radians(b - a)))))))
    if separation < MIN_PROBE_ANGLE:
        raise ValueError(
            f"{caller}: probes {list(out)} at {a:g} and {b:g} degrees are {separation:.3g} "
            f"degrees from parallel (at least {MIN_PROBE_ANGLE:g} needed): they cannot "
            "resolve x and y"
        )
    return out


def node_probes(caller: str, probes) -> dict:
    """Several probe pairs, `{node: (x_column, y_column)}` or `{node: {column: angle, ...}}`,
    as node -> checked probe mapping (`check_probes`; a pair of names reads the x and y
    axes); `{}` where `probes` is one pair's mapping (column names as keys) or None."""
    if probes is None or not hasattr(probes, "items") or not probes:
        return {}
    keys = list(probes)
    if all(isinstance(k, str) for k in keys):
        return {}
    out = {}
    for node, pair in probes.items():
        if isinstance(node, bool) or not isinstance(node, (int, np.integer)) or node < 0:
            raise ValueError(
                f"{caller}: probes' keys are column names (one pair) or nodes (several pairs, "
                f"integers >= 0); got {node!r}"
            )
        if isinstance(pair, (tuple, list)):
            if len(pair) != 2 or not all(isinstance(c, str) for c in pair):
                raise ValueError(
                    f"{caller}: probes[{node}] must be (x_column, y_column), got {pair!r}"
                )
            pair = {pair[0]: 0.0, pair[1]: 90.0}
        out[int(node)] = check_probes(f"{caller}: probes[{node}]", pair)
    return out


def _direction(angle: float) -> tuple[float, float]:
    """(cos, sin) of an angle in degrees, exact on the axes (so x, y probes pass unchanged)."""
    quarter = angle / 90.0
    if quarter == round(quarter):
        return [(1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0)][round(quarter) % 4]
    return math.cos(math.radians(angle)), math.sin(math.radians(angle))


def probes_to_xy(probes: dict, readings: list) -> tuple[np.ndarray, np.ndarray]:
    """(x, y) from two probe readings s_i = x cos(theta_i) + y sin(theta_i) (Cramer's rule)."""
    (c1, s1), (c2, s2) = (_direction(a) for a in probes.values())
    r1, r2 = (np.asarray(r, dtype=np.float64) for r in readings)
    det = c1 * s2 - s1 * c2
    return (s2 * r1 - s1 * r2) / det, (c1 * r2 - c2 * r1) / det


def xy_to_probes(probes: dict, x, y) -> list[np.ndarray]:
    """The two probe readings of displacements (x, y) (the inverse of `probes_to_xy`)."""
    return [c * np.asarray(x) + s * np.asarray(y) for c, s in map(_direction, probes.values())]


def keyphasor_reference(caller: str, t: np.ndarray, pulse: np.ndarray):
    """(t0, speed) from a keyphasor column: the fitted first pulse time and shaft speed.

    See the module docstring ("Keyphasor"). Raises `ValueError` for fewer than two rising
    edges or a speed that varies by more than `SPEED_TOLERANCE`.
    """
    pulse = np.asarray(pulse, dtype=np.float64)
    if not np.all(np.isfinite(pulse)):
        raise ValueError(f"{caller}: the keyphasor column must be finite")
    on = pulse != 0
    edges = np.flatnonzero(on[1:] & ~on[:-1]) + 1
    if edges.size < 2:
        raise ValueError(
            f"{caller}: the keyphasor column holds {edges.size} rising edge(s); at least two "
            "once-per-revolution pulses are needed to measure the speed"
        )
    times = 0.5 * (t[edges] + t[edges - 1])
    k = np.arange(edges.size)
    period, t0 = np.polyfit(k, times, 1)
    if not period > 0:
        raise ValueError(f"{caller}: the keyphasor pulses are not increasing in time")
    step = float(np.median(np.diff(t)))
    deviation = np.abs(times - (t0 + k * period))
    periods = np.diff(times)
    variation = max(0.0, float(deviation.max()) - step) / period
    if variation > SPEED_TOLERANCE:
        raise ValueError(
            f"{caller}: the shaft speed varies during the record: keyphasor pulses deviate "
            f"from a constant speed by up to {deviation.max() / period:.3g} of a revolution "
            f"({variation:.3g} beyond one sampling interval; periods from {periods.min():.6g} "
            f"to {periods.max():.6g} s, i.e. {100 * (periods.max() - periods.min()) / period:.3g} "
            f"% of the mean), more than the {SPEED_TOLERANCE:g} allowed; cut the record to a "
            "stretch of constant speed"
        )
    return float(t0), 2.0 * math.pi / float(period)


def resample_uniform(t: np.ndarray, columns: list) -> tuple[np.ndarray, list]:
    """Columns interpolated (piecewise cubic Lagrange, 4 neighbours) onto a uniform grid
    of the median sampling interval spanning the record."""
    step = float(np.median(np.diff(t)))
    count = math.floor((t[-1] - t[0]) / step + 1e-9) + 1
    grid = t[0] + step * np.arange(count)
    i = np.clip(np.searchsorted(t, grid, side="right") - 2, 0, t.size - 4)
    nodes = np.stack([t[i + j] for j in range(4)])
    weights = []
    for j in range(4):
        w = np.ones_like(grid)
        for m in range(4):
            if m != j:
                w = w * (grid - nodes[m]) / (nodes[j] - nodes[m])
        weights.append(w)
    out = [sum(w * np.asarray(c)[i + j] for j, w in enumerate(weights)) for c in columns]
    return grid, out
