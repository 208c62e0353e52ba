r"""A model without any force element: a linear Jeffcott rotor with no stator, defined here.
Its vector field has no contact law and no switching function (`switching` is None), so
the step controller, which `simulate` wraps around a switching function by default, must
run unwrapped; its settled response is the closed-form unbalance response
$u_x + i u_y = U e^{i\tau}$, $U = e / (\omega^2/n^2 - 1 + i c/(m n))$, $\omega^2 = k/m$.
"""

import diffrax
import equinox as eqx
import jax.numpy as jnp
import numpy as np
import pytest

import rotorjax as rj
from rotorjax._integrate._controller import landing_controller, switching_controller
from rotorjax._model._interface import AbstractModel

M, K, C, E = 15.0, 2.0e6, 1100.0, 8.0e-5  # kg, N/m, N s/m, m


class _FreeField(eqx.Module):
    r"""The right-hand side in tau: $u'' = -c/(m n) u' - k/(m n^2) u + e (\cos\tau, \sin\tau)$."""

    model: "FreeJeffcott"
    speed: object

    def __call__(self, tau, x, args=None):
        p, n = self.model, self.speed
        ux, vx, uy, vy = x[0], x[1], x[2], x[3]
        ax = -p.c / (p.m * n) * vx - p.k / (p.m * n**2) * ux + p.e * jnp.cos(tau)
        ay = -p.c / (p.m * n) * vy - p.k / (p.m * n**2) * uy + p.e * jnp.sin(tau)
        return jnp.stack([vx, ax, vy, ay])

    def switching(self, x):
        """No force has a kink."""
        return None


class FreeJeffcott(AbstractModel):
    """A disc on isotropic springs and dampers, unbalanced, touching nothing (SI units)."""

    m: object
    k: object
    c: object
    e: object
    state_size = 4

    def vector_field(self, contact, speed, fast_forcing=False):
        return _FreeField(self, jnp.asarray(speed, dtype=jnp.float64))

    def initial_state(self):
        return jnp.zeros(4)

    def divergence_bound(self):
        return 100.0 * self.e

    @property
    def omega_bar(self):
        return jnp.sqrt(self.k / self.m)

    def output(self, states):
        return jnp.asarray(states)

    @property
    def clearance(self):
        """No stator: the eccentricity is the length the analyses scale by."""
        return self.e


def _model():
    return FreeJeffcott(*(jnp.asarray(v) for v in (M, K, C, E)))


def test_a_field_without_a_switching_function_leaves_the_controller_unwrapped():
    """The controllers of `control="switching"` and `"landing"` are the PID controller
    itself for this model, and wrap it for the paper's rotor with the hard law."""
    pid = diffrax.PIDController(rtol=1e-9, atol=1e-13)
    field = _model().vector_field(rj.HardContact(), 1.5 * float(_model().omega_bar))
    for wrap in (switching_controller, landing_controller):
        assert wrap(pid, field, jnp.zeros(4)) is pid
    paper = rj.presets.symmetric(1, c=4820.0)
    rub = rj.VectorField(paper, rj.HardContact(), 1.5 * float(paper.omega_bar))
    for wrap in (switching_controller, landing_controller):
        assert wrap(pid, rub, jnp.zeros(4)) is not pid


@pytest.mark.parametrize("ratio", [0.7, 1.5])
def test_a_model_without_a_rub_runs_to_the_closed_form_response(ratio):
    model = _model()
    response = rj.simulate(model, ratio, revolutions=60, keep=1, samples_per_revolution=16)
    response = response.check()
    n = float(response.speed)
    U = E / (K / (M * n**2) - 1.0 + 1j * C / (M * n))
    z = U * np.exp(1j * np.asarray(response.tau))
    want = np.stack([z.real, (1j * z).real, z.imag, (1j * z).imag], axis=-1)
    np.testing.assert_allclose(response.waveform, want, rtol=0, atol=1e-7 * abs(U))
