r"""Axis units and labels the figures share: frequency in orders of the shaft speed
(`"order"`), Hz or cycles per minute (`"cpm"`); shaft speed as $n/\bar\omega_n$
(`"ratio"`), rad/s or rpm; displacements in clearance units; a sweep's controls.
"""

import math

import numpy as np

FREQUENCY_UNITS = ("order", "Hz", "cpm")
SPEED_UNITS = ("ratio", "rad/s", "rpm")
MICRONS = 1e6
_DELTA = r"\delta"
LABELS = {
    "ux": rf"$u_x/{_DELTA}$ (–)",
    "uy": rf"$u_y/{_DELTA}$ (–)",
    "r": rf"$r/{_DELTA}$ (–)",
    "x": rf"$x/{_DELTA}$ (–)",
    "y": rf"$y/{_DELTA}$ (–)",
}


CONTROL_LABELS = {
    "speed_ratio": r"shaft speed $n/\bar\omega_n$ (–)",
    "speed": r"shaft speed $n$ (rad/s)",
    "kxx/kyy": r"$k_{xx}/k_{yy}$ (–)",
    "kxy/kyy": r"$k_{xy}/k_{yy}$ (–)",
}


def check_unit(caller: str, kind: str, unit: str, allowed) -> None:
    if unit not in allowed:
        raise ValueError(f"{caller}: {kind} must be one of {', '.join(allowed)}; got {unit!r}")


def speed_in(unit: str, speed, omega_bar):
    """Shaft speed `speed` (rad/s) in `unit`: "ratio" ($n/\\bar\\omega_n$), "rad/s", "rpm"."""
    speed = np.asarray(speed, dtype=np.float64)
    if unit == "ratio":
        return speed / np.asarray(omega_bar, dtype=np.float64)
    if unit == "rad/s":
        return speed
    return speed * 60.0 / (2.0 * math.pi)


def speed_label(unit: str) -> str:
    return {
        "ratio": r"shaft speed $n/\bar\omega_n$ (–)",
        "rad/s": r"shaft speed $n$ (rad/s)",
        "rpm": r"shaft speed $n$ (rpm)",
    }[unit]


def frequency_in(unit: str, order, speed):
    """Frequency of `order` (multiples of the shaft speed `speed`, rad/s) in `unit`:
    "order", "Hz" or "cpm" (cycles per minute). Broadcasts `order` against `speed`."""
    order = np.asarray(order, dtype=np.float64)
    if unit == "order":
        return order * np.ones_like(np.asarray(speed, dtype=np.float64))
    hertz = order * np.asarray(speed, dtype=np.float64) / (2.0 * math.pi)
    return hertz if unit == "Hz" else 60.0 * hertz


def frequency_label(unit: str, signed: bool = True) -> str:
    tail = "; < 0: backward whirl" if signed else ""
    return {
        "order": f"frequency / shaft speed (orders{tail})",
        "Hz": f"frequency (Hz{tail})",
        "cpm": f"frequency (cycles/min{tail})",
    }[unit]


def cell_edges(values):
    """Cell edges around 1-D centres (for pcolormesh)."""
    v = np.asarray(values, dtype=np.float64)
    if v.size == 1:
        return np.array([v[0] - 0.5, v[0] + 0.5])
    middle = (v[1:] + v[:-1]) / 2
    return np.concatenate([[2 * v[0] - middle[0]], middle, [2 * v[-1] - middle[-1]]])
