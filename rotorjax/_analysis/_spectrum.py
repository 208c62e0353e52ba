r"""Frequency spectra of a response: amplitude spectra of $u_x, u_y$ and the full spectrum.

Frequencies are in orders of the shaft speed (cycles per revolution): the synchronous line
is at 1, a period-$k$ response has lines at multiples of $1/k$ (Section 3.1.1). Because
`Response.tau` samples whole revolutions uniformly, the FFT of `keep` kept revolutions has
bins exactly $1/$`keep` orders apart, so every line of a period-$k$ response with `keep` a
multiple of $k$ falls on a bin.

**Window and resolution.** The default Hann window keeps the broadband floor of a chaotic
response from leaking over the lines; its main lobe is $\pm 2$ bins wide, so two lines
$1/k$ orders apart are resolved when `keep` $\geq 4k$ (48 revolutions for the period-12
response of Fig. 6; use a multiple of 12 so the lines sit on bins). Amplitudes are
corrected for the window's coherent gain, so a line on a bin reads its true amplitude.
`window="rectangular"` is exact (no leakage at all) for a periodic response whose period
divides `keep`. The mean (the static offset under gravity) is removed before windowing,
so it does not leak into the low subharmonics, and is reported as the 0-order line.

**Measured orbits.** Both functions accept an `Orbit` (a probe record) as well: its
samples per revolution need not be whole and its span need not be a whole number of
revolutions, so the lines fall between bins in general; the Hann window keeps their
leakage local, and its scalloping loss (1.42 dB for a line midway between two bins) bounds
how low a line between bins reads.
"""

from typing import Literal

import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from .._integrate._solve import Response
from .._layout import Layout, register
from .._model._dataset import AbstractSavable
from ._orbit import Orbit


class Spectrum(AbstractSavable):
    """One-sided amplitude spectra of $u_x$ and $u_y$.

    **Fields:**

    - `order`: frequency / shaft speed, shape `(bins,)`, from 0 to the Nyquist order.
    - `ux`, `uy`: amplitude (m) of the cosine at each order, shape `(..., bins)`; the
      0-order entry is the absolute mean.
    """

    order: Float[Array, " bins"]
    ux: Float[Array, "... bins"]
    uy: Float[Array, "... bins"]


register(
    Spectrum,
    Layout(
        dims={"order": ("order",), "ux": ("order",), "uy": ("order",)},
        units={"order": "1", "ux": "m", "uy": "m"},
        coords=("order",),
    ),
)


class FullSpectrum(AbstractSavable):
    r"""Full spectrum of the orbit $z = u_x + i u_y$.

    A term $a\,e^{i\nu\tau}$ of $z$ is a circular whirl of radius $a$ at $\nu$ orders: forward
    (with the shaft) for $\nu > 0$, backward for $\nu < 0$. An elliptical orbit at order
    $\nu$ shows both $\pm\nu$; the imbalance response of a symmetric linear rotor only $+1$.

    **Fields:**

    - `order`: signed frequency / shaft speed, shape `(bins,)`, ascending.
    - `amplitude`: whirl radius (m) at each order, shape `(..., bins)`; the 0-order entry
      is the distance of the orbit's centre from the origin.
    """

    order: Float[Array, " bins"]
    amplitude: Float[Array, "... bins"]

    @property
    def forward(self):
        """`(order, amplitude)` of the forward whirl components, order > 0."""
        sel = np.asarray(self.order) > 0
        return self.order[sel], self.amplitude[..., sel]

    @property
    def backward(self):
        """`(order, amplitude)` of the backward whirl components, as positive orders."""
        sel = np.asarray(self.order) < 0
        return -self.order[sel][::-1], self.amplitude[..., sel][..., ::-1]


register(
    FullSpectrum,
    Layout(
        dims={"order": ("order",), "amplitude": ("order",)},
        units={"order": "1", "amplitude": "m"},
        coords=("order",),
    ),
)


def _window(n: int, window: str) -> np.ndarray:
    if window == "hann":
        # The periodic Hann window: whole revolutions in, no repeated end sample.
        return 0.5 - 0.5 * np.cos(2.0 * np.pi * np.arange(n) / n)
    if window == "rectangular":
        return np.ones(n)
    raise ValueError(f"spectrum: window must be 'hann' or 'rectangular', got {window!r}")


def _windowed_fft(signal, window: str, one_sided: bool):
    n = signal.shape[-1]
    w = jnp.asarray(_window(n, window))
    mean = jnp.mean(signal, axis=-1, keepdims=True)
    wiggle = (signal - mean) * w
    coefficients = (jnp.fft.rfft if one_sided else jnp.fft.fft)(wiggle, axis=-1)
    return coefficients / jnp.sum(w), mean[..., 0]


def _signals(record, caller: str):
    """(ux, uy, samples per revolution) of a `Response` or an `Orbit`."""
    if isinstance(record, Orbit):
        return record.x, record.y, record.samples_per_revolution
    if not isinstance(record, Response):
        raise TypeError(f"{caller}: pass a Response or an Orbit, got {type(record).__name__}")
    _check(record, caller)
    return record.ux, record.uy, record.samples_per_revolution


def _check(response: Response, caller: str) -> None:
    if response.waveform.shape[-2] < 2:
        raise ValueError(f"{caller}: the response needs at least 2 waveform samples")
    ok = np.asarray(response.success)
    if not np.all(ok):
        raise ValueError(f"{caller}: the response is from a failed solve ({response.reason})")


def spectrum(
    response: Response | Orbit, *, window: Literal["hann", "rectangular"] = "hann"
) -> Spectrum:
    """Amplitude spectra of $u_x$ and $u_y$ over the kept revolutions (Figs. 3-13 (c)).

    **Arguments:**

    - `response`: a successful `Response` (batched ones give batched spectra), or a
      measured `Orbit`.
    - `window`: "hann" (default) or "rectangular"; see the module notes on resolution.

    **Returns:** a `Spectrum`.
    """
    ux, uy, per_revolution = _signals(response, "spectrum")
    n = ux.shape[-1]
    order = jnp.asarray(np.fft.rfftfreq(n, d=1.0 / per_revolution))
    amplitudes = []
    for signal in (ux, uy):
        coefficients, mean = _windowed_fft(signal, window, one_sided=True)
        # One-sided: a real cosine's energy is split between +-nu, hence the factor 2.
        amplitude = 2.0 * jnp.abs(coefficients)
        if n % 2 == 0:
            amplitude = amplitude.at[..., -1].divide(2.0)
        amplitudes.append(amplitude.at[..., 0].set(jnp.abs(mean)))
    return Spectrum(order=order, ux=amplitudes[0], uy=amplitudes[1])


def full_spectrum(
    response: Response | Orbit, *, window: Literal["hann", "rectangular"] = "hann"
) -> FullSpectrum:
    r"""Full spectrum of the orbit: forward and backward whirl, from $u_x + i u_y$.

    Rub diagnostics read backward whirl (negative orders) as a sign of dry-friction
    contact [50-54]. Resolution and window as for `spectrum`.

    **Arguments:**

    - `response`: a successful `Response`, or a measured `Orbit`.
    - `window`: "hann" (default) or "rectangular".

    **Returns:** a `FullSpectrum`, orders ascending from $-$Nyquist to Nyquist.
    """
    ux, uy, per_revolution = _signals(response, "full_spectrum")
    order, amplitude = _full_amplitude_of(ux, uy, per_revolution, window)
    return FullSpectrum(order=jnp.asarray(order), amplitude=amplitude)


def full_amplitude(response: Response, window: str = "hann"):
    """`(order, amplitude)` of the full spectrum, unchecked and traceable (the orders are
    static): what `full_spectrum` returns, and what a sweep keeps per member."""
    return _full_amplitude_of(response.ux, response.uy, response.samples_per_revolution, window)


def _full_amplitude_of(ux, uy, per_revolution, window: str = "hann"):
    n = ux.shape[-1]
    z = ux + 1j * uy
    coefficients, mean = _windowed_fft(z, window, one_sided=False)
    amplitude = jnp.abs(coefficients).at[..., 0].set(jnp.abs(mean))
    order = np.fft.fftfreq(n, d=1.0 / per_revolution)
    index = np.argsort(order, kind="stable")
    return order[index], amplitude[..., index]
