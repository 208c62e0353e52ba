"""Spectra against synthetic signals whose lines are known in closed form."""

import equinox as eqx
import jax.numpy as jnp
import numpy as np
import pytest

import rotorjax
from rotorjax import presets

TWO_PI = 2.0 * np.pi


def _response(ux, uy, samples_per_revolution):
    """A Response holding a given waveform (the spectra read only ux, uy and the sampling)."""
    n = ux.shape[-1]
    tau = TWO_PI * np.arange(n) / samples_per_revolution
    waveform = np.stack([ux, np.zeros(n), uy, np.zeros(n)], axis=-1)
    return rotorjax.Response(
        params=presets.symmetric(1, c=4820.0),
        contact=rotorjax.HardContact(),
        speed=jnp.asarray(300.0),
        tau=jnp.asarray(tau),
        waveform=jnp.asarray(waveform),
        poincare=jnp.asarray(waveform[::samples_per_revolution]),
        final_state=jnp.asarray(waveform[-1]),
        success=jnp.asarray(True),
        result=jnp.asarray(0),
        num_steps=jnp.asarray(0),
        num_rejected=jnp.asarray(0),
        samples_per_revolution=samples_per_revolution,
    )


# A period-12 like signal: lines at multiples of 1/12 order, plus an offset (gravity sag).
LINES = {1 / 12: 3e-6, 1 / 6: 1e-6, 11 / 12: 5e-7, 1.0: 4e-5, 13 / 12: 2e-6, 2.0: 7e-6}
MEAN = -4e-5


def _tone_signal(tau, phase_seed=0):
    rng = np.random.default_rng(phase_seed)
    signal = np.full_like(tau, MEAN)
    for order, amplitude in LINES.items():
        signal += amplitude * np.cos(order * tau + rng.uniform(0, TWO_PI))
    return signal


@pytest.mark.parametrize("window", ["hann", "rectangular"])
def test_spectrum_recovers_lines_of_a_period12_signal(window):
    keep, spp = 48, 32  # keep = 4 * 12: lines 1/12 apart are 4 bins apart
    tau = TWO_PI * np.arange(keep * spp) / spp
    ux, uy = _tone_signal(tau, 0), _tone_signal(tau, 1)
    s = rotorjax.spectrum(_response(ux, uy, spp), window=window)
    order = np.asarray(s.order)
    assert np.allclose(np.diff(order), 1 / keep)
    assert order[-1] == pytest.approx(spp / 2)
    for values in (np.asarray(s.ux), np.asarray(s.uy)):
        assert values[0] == pytest.approx(abs(MEAN), rel=1e-12)
        for line, amplitude in LINES.items():
            i = int(round(line * keep))
            assert values[i] == pytest.approx(amplitude, rel=1e-9, abs=1e-18)
        # Away from the lines (and, for Hann, their +-1 bin main lobe) there is nothing.
        near = np.zeros(order.size, bool)
        near[0] = True
        for line in LINES:
            i = int(round(line * keep))
            near[max(i - 1, 0) : i + 2] = True
        assert np.max(values[~near]) < 1e-18


def test_full_spectrum_separates_forward_and_backward_whirl():
    keep, spp = 24, 32
    tau = TWO_PI * np.arange(keep * spp) / spp
    # An elliptical synchronous orbit (a, b semi-axes) is a forward circle of (a + b)/2 and
    # a backward one of (a - b)/2; add a backward half-order whirl of radius 2e-6.
    a, b, c = 5e-5, 2e-5, 2e-6
    z = a * np.cos(tau) + 1j * b * np.sin(tau) + c * np.exp(-0.5j * tau) + (1e-5 - 3e-5j)
    s = rotorjax.full_spectrum(_response(z.real, z.imag, spp))
    order, amplitude = np.asarray(s.order), np.asarray(s.amplitude)
    assert np.all(np.diff(order) > 0)

    def at(nu):
        return amplitude[np.argmin(np.abs(order - nu))]

    assert at(1.0) == pytest.approx((a + b) / 2, rel=1e-9)
    assert at(-1.0) == pytest.approx((a - b) / 2, rel=1e-9)
    assert at(-0.5) == pytest.approx(c, rel=1e-9)
    assert at(0.5) < 1e-18
    assert at(0.0) == pytest.approx(abs(1e-5 - 3e-5j), rel=1e-12)
    forward_order, forward = s.forward
    backward_order, backward = s.backward
    assert np.all(np.asarray(forward_order) > 0) and np.all(np.asarray(backward_order) > 0)
    assert np.asarray(backward)[np.argmin(np.abs(np.asarray(backward_order) - 0.5))] == (
        pytest.approx(c, rel=1e-9)
    )


def test_spectrum_rejects_bad_window_and_failed_response():
    tau = TWO_PI * np.arange(64) / 16
    response = _response(np.cos(tau), np.sin(tau), 16)
    with pytest.raises(ValueError, match="window"):
        rotorjax.spectrum(response, window="hamming")
    failed = _response(np.cos(tau), np.sin(tau), 16)
    failed = eqx.tree_at(lambda r: (r.success, r.result), failed, (jnp.asarray(False), 3))
    with pytest.raises(ValueError, match="failed"):
        rotorjax.full_spectrum(failed)
