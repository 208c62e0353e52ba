"""The figures. Every function returns a matplotlib `Figure` (saving it is the caller's
choice); import matplotlib's backend as you like before calling (the CLI uses Agg).

**Where a figure lives.** This file only re-exports. A figure's module is the kind of
object it draws, as its first argument says:

- `_model.py`: a model alone, before any solve: the forcing terms (Fig. 14,
  `gravity_figure`), the Campbell diagram and mode shapes (`campbell`,
  `mode_shape_figure`);
- `_response.py`: one record: a simulated `Response`, a measured `Orbit`, a `Fit`
  (`response_figure`, the paper's four panels; `orbit_figure`; `fit_figure`);
- `_diagrams.py`: many members against their controls: a `Sweep`, a `Branch`, `Basins`
  (`bifurcation_figure`, `branches_figure`, `cascade_figure`, `regime_map`,
  `basin_figure`);
- `_redraw.py`: `redraw`, which picks the figures that fit a result;
- `_units.py`: no figure; the axis units and labels the others share (`speed_in`,
  `speed_label`: a shaft speed in a figure's unit, and its axis label).
"""

from ._diagrams import basin_figure as basin_figure
from ._diagrams import bifurcation_figure as bifurcation_figure
from ._diagrams import branches_figure as branches_figure
from ._diagrams import cascade_figure as cascade_figure
from ._diagrams import regime_map as regime_map
from ._model import campbell as campbell
from ._model import gravity_figure as gravity_figure
from ._model import mode_shape_figure as mode_shape_figure
from ._redraw import redraw as redraw
from ._response import fit_figure as fit_figure
from ._response import orbit_figure as orbit_figure
from ._response import response_figure as response_figure
from ._units import speed_in as speed_in
from ._units import speed_label as speed_label

__all__ = [
    "basin_figure",
    "bifurcation_figure",
    "branches_figure",
    "campbell",
    "cascade_figure",
    "fit_figure",
    "gravity_figure",
    "mode_shape_figure",
    "orbit_figure",
    "redraw",
    "regime_map",
    "response_figure",
]
