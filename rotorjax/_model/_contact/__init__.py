r"""Rotor-stator contact laws: the paper's linear law (Eqs. 3-9) and a family around it.

- `_base.py`: the interface (`AbstractContact.force`, positions and optionally velocities
  and the shaft speed) and the force every hard law shares;
- `_normal.py`: `HardContact` (linear, the paper's) and `HertzContact` (power law), each
  optionally Hunt-Crossley damped;
- `_friction.py`: `Coulomb` (the paper's fixed direction) and `SlipFriction` (on the
  contact point's slip velocity);
- `_regularise.py`, `_smooth.py`: the one $C^2$ blend and `SmoothContact(width, law)`.
"""

from ._base import AbstractContact as AbstractContact
from ._base import AbstractHardLaw as AbstractHardLaw
from ._base import gap as gap
from ._base import law_parameters as law_parameters
from ._base import replace_law_parameters as replace_law_parameters
from ._friction import AbstractFriction as AbstractFriction
from ._friction import Coulomb as Coulomb
from ._friction import SlipFriction as SlipFriction
from ._normal import HardContact as HardContact
from ._normal import HertzContact as HertzContact
from ._normal import matched_hertz as matched_hertz
from ._smooth import SmoothContact as SmoothContact
