"""rotorjax: a differentiable JAX simulator of rotor-stator rub.

The model is the asymmetrically supported 2-DOF rotor with stator contact of Varney &
Green, J. Sound Vib. 2015 (Eqs. 10-13). Importing rotorjax enables JAX's float64 mode
(``jax_enable_x64``): the paper's tolerances (rtol 1e-9, atol 1e-13 m) are meaningless in
float32. Importing it therefore changes the default dtype of JAX for the whole process.
"""

import jax

jax.config.update("jax_enable_x64", True)
if not jax.config.read("jax_enable_x64"):  # pragma: no cover - defensive
    raise ImportError("rotorjax needs JAX float64 (jax_enable_x64) and could not enable it")

from . import presets as presets
from ._analysis._branch import Branch as Branch
from ._analysis._branch import BranchEvent as BranchEvent
from ._analysis._classify import classify as classify
from ._analysis._classify import poincare_period as poincare_period
from ._analysis._continuation import continuation as continuation
from ._analysis._harmonic import HarmonicOrbit as HarmonicOrbit
from ._analysis._harmonic import harmonic_balance as harmonic_balance
from ._analysis._lyapunov import LyapunovExponent as LyapunovExponent
from ._analysis._lyapunov import LyapunovSpectrum as LyapunovSpectrum
from ._analysis._lyapunov import lyapunov as lyapunov
from ._analysis._lyapunov import lyapunov_spectrum as lyapunov_spectrum
from ._analysis._orbit import Orbit as Orbit
from ._analysis._orbit import synthetic_orbit as synthetic_orbit
from ._analysis._orbit import synthetic_probe_record as synthetic_probe_record
from ._analysis._periodic import PeriodicOrbit as PeriodicOrbit
from ._analysis._periodic import periodic_orbit as periodic_orbit
from ._analysis._spectrum import FullSpectrum as FullSpectrum
from ._analysis._spectrum import Spectrum as Spectrum
from ._analysis._spectrum import full_spectrum as full_spectrum
from ._analysis._spectrum import spectrum as spectrum
from ._batch._devices import use_cpu_cores as use_cpu_cores
from ._batch._maps import REGIMES as REGIMES
from ._batch._maps import Basins as Basins
from ._batch._maps import basins as basins
from ._batch._maps import classify_sweep as classify_sweep
from ._batch._result import Sweep as Sweep
from ._batch._sweep import sweep as sweep
from ._identify import ContactLawComparison as ContactLawComparison
from ._identify import Fit as Fit
from ._identify import MultipleShooting as MultipleShooting
from ._identify import compare_contact_laws as compare_contact_laws
from ._identify import identify as identify
from ._identify import multiple_shooting as multiple_shooting
from ._integrate._solve import Response as Response
from ._integrate._solve import simulate as simulate
from ._integrate._tsit5 import UnrolledTsit5 as UnrolledTsit5
from ._io import load as load
from ._io import save as save
from ._model._contact import AbstractContact as AbstractContact
from ._model._contact import AbstractFriction as AbstractFriction
from ._model._contact import Coulomb as Coulomb
from ._model._contact import HardContact as HardContact
from ._model._contact import HertzContact as HertzContact
from ._model._contact import SlipFriction as SlipFriction
from ._model._contact import SmoothContact as SmoothContact
from ._model._contact import matched_hertz as matched_hertz
from ._model._controls import CONTROLS as CONTROLS
from ._model._elements._bearing import BearingCoefficients as BearingCoefficients
from ._model._elements._bearing import JournalBearing as JournalBearing
from ._model._elements._rub import Rub as Rub
from ._model._elements._rub import Stator as Stator
from ._model._fe._rotor import FERotor as FERotor
from ._model._gravity import gravity_forcing as gravity_forcing
from ._model._gravity import gravity_threshold as gravity_threshold
from ._model._misc import VERSION
from ._model._params import RotorParams as RotorParams
from ._model._rigid import DimensionalVectorField as DimensionalVectorField
from ._model._rigid import VectorField as VectorField
from ._model._statics import equilibrium_state as equilibrium_state
from ._model._statics import static_state as static_state

__version__ = VERSION
del VERSION


def __getattr__(name):
    # `rotorjax.plot` is imported on first use, so that importing rotorjax pulls in no
    # matplotlib.
    if name == "plot":
        import importlib

        return importlib.import_module(".plot", __name__)
    raise AttributeError(f"module 'rotorjax' has no attribute {name!r}")
