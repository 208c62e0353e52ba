"""The figures that fit a result, by name: what `rotorjax plot FILE` draws."""

from ._diagrams import basin_figure, bifurcation_figure, branches_figure, cascade_figure
from ._diagrams import regime_map
from ._response import orbit_figure, response_figure


def redraw(result, *, delta: float | None = None) -> dict:
    """The figures that fit a result, by name: what `rotorjax plot FILE` draws.

    - `Response`: `"response"` (the four panels) and `"orbit"`;
    - `Sweep`: a two-parameter grid: `"regime_map"` (`plot.regime_map`: the verdicts,
      and the exponents when it has them); one control: `"bifurcation_ux"`,
      `"bifurcation_uy"`, and `"cascade"` and `"cascade_map"` when it kept spectra;
    - `Basins`: `"basins"` (`plot.basin_figure`);
    - `Branch`: `"branches"`; `Fit`: `"orbit"` (measured and fitted);
    - `Orbit` (measured): `"orbit"`, given `delta`;
    - `PeriodicOrbit`: `"orbit"`, the orbit integrated over one period from its fixed
      point with its own contact law (a short solve).

    **Arguments:** `result`: a rotorjax result, e.g. from `rotorjax.load`; `delta`: the
    clearance (m) for a measured `Orbit`.

    **Returns:** a dict name -> matplotlib `Figure`.

    **Raises:** `TypeError` for a result with no figure.
    """
    from .._analysis._branch import Branch
    from .._analysis._orbit import Orbit
    from .._analysis._periodic import PeriodicOrbit
    from .._batch._maps import Basins
    from .._batch._sweep import Sweep
    from .._integrate._solve import Response, simulate

    if isinstance(result, Response):
        return {"response": response_figure(result), "orbit": orbit_figure(result)}
    if isinstance(result, Basins):
        return {"basins": basin_figure(result)}
    if isinstance(result, Sweep) and isinstance(result.name, tuple):
        return {"regime_map": regime_map(result)}
    if isinstance(result, Sweep):
        out = {f"bifurcation_{c}": bifurcation_figure(result, coordinate=c) for c in ("ux", "uy")}
        if getattr(result, "spectrum", None) is not None:
            out["cascade"] = cascade_figure(result)
            out["cascade_map"] = cascade_figure(result, style="map")
        return out
    if isinstance(result, Branch):
        return {"branches": branches_figure(result)}
    if isinstance(result, Orbit):
        return {"orbit": orbit_figure(result, delta=delta)}
    if isinstance(result, PeriodicOrbit):
        result.check()
        k = result.period
        # With the orbit's own contact law, which its period and state belong to.
        response = simulate(
            result.params,
            speed=result.speed,
            x0=result.state,
            revolutions=k,
            keep=k,
            contact=result.contact,
        )
        return {"orbit": orbit_figure(response)}
    if hasattr(result, "measured") and hasattr(result, "model"):
        return {"orbit": orbit_figure(result)}
    raise TypeError(f"rotorjax plot: no figure for a {type(result).__name__}")
