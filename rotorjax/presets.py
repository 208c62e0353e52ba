r"""Named parameter sets of Varney & Green (2015), Appendix A.

`symmetric(i)` is Table A1's "symmetric rotor parameter set i" ($k_{xx} = k_{yy} = k$,
$k_{xy} = 0$) and `asymmetric(i)` is Table A2's "asymmetric rotor parameter set i". Values
the paper gives only in the text are required keywords. Any field can be overridden by
keyword, e.g. `symmetric(1, c=4820.0, g=0.0)`; `zeta=` sets $c = 2 m\bar\omega_n\zeta$.

**The kc row of Table A1.** The row is printed "kc/k" with values 20 (PS1-PS5) and 32.34
(PS6). Read literally (kc = 20 k) the paper's Figs. 3-6 and 10 do not reproduce: at
$n = 1.54\,\omega_n$ with kc = 20 k, the c = 4820 case is not the period-2 orbit of Fig. 4.
Read as $\sqrt{k_c/k} = \omega_c/\omega_n$ (so kc = 400 k), the whole c-sequence
P1, P2, P3, P12, chaos of Figs. 3-6 and 10 reproduces, and this is how Fig. 9's caption
states PS6's value ("$\sqrt{k_c/k} = 32.34$"). We use kc = (row value)$^2$ k; the tests
(`tests/test_paper_cases.py`) check both readings. Table A2 gives kc directly
(100 kxx, 100 kyy, 2e8 N/m) and reproduces Fig. 16 as printed.

All values SI: m (kg), stiffness (N/m), c (N s/m), e and delta (m).
"""

from typing import NamedTuple

from ._model._params import RotorParams

# Table A1: (m, k, c or None when given in the text, e, delta, mu, sqrt(kc/k)).
_TABLE_A1 = {
    1: (15.0, 2.0e6, None, 5.0e-5, 9.0e-5, 0.25, 20.0),
    2: (15.0, 2.0e6, None, 8.0e-5, 1.5e-4, 0.15, 20.0),
    3: (5.0, 1.0e6, 1341.6, 4.0e-5, 9.0e-5, 0.2, 20.0),
    4: (15.0, 2.0e6, 3834.1, 5.0e-5, 9.0e-5, 0.25, 20.0),
    5: (15.0, 2.0e6, 3834.1, 4.0e-5, 9.0e-5, 0.25, 20.0),
    6: (5.0, 2.0e6, 2529.8, 8.0e-5, 1.5e-4, 0.2, 32.34),
}

# Table A2: (m, kxx, kyy, kxy or None when given in the text, c, e, delta, mu, kc).
_TABLE_A2 = {
    1: (5.0, 0.5e6, 1.0e6, None, 1908.6, 5.0e-5, 9.0e-5, 0.2, 100 * 0.5e6),
    2: (5.0, 1.0e5, 1.0e6, 0.0, 1177.3, 5.0e-5, 9.0e-5, 0.2, 100 * 1.0e6),
    3: (1.0, 1.0e5, 3.0e5, 0.0, 302.4, 6.0e-5, 1.2e-4, 0.2, 2.0e8),
    4: (1.0, 3.0e5, 1.0e5, 0.0, 302.4, 6.0e-5, 1.2e-4, 0.2, 2.0e8),
}

# Where the text gives the value a table leaves out.
_TEXT_C = {
    1: "Figs. 3-6 and 10 use c = 3943.6, 4820.0, 4381.8, 4321.5, 4309.5 N s/m",
    2: "Fig. 15 uses c = 4685.2 N s/m",
}


NAMES: tuple[str, ...] = tuple(f"sym{i}" for i in _TABLE_A1) + tuple(f"asym{i}" for i in _TABLE_A2)
"""The short names `by_name` accepts: ``"sym1"``..``"sym6"``, ``"asym1"``..``"asym4"``."""

REQUIRED: dict[str, tuple[str, ...]] = {
    **{f"sym{i}": ("c", "zeta") for i, row in _TABLE_A1.items() if row[2] is None},
    **{f"asym{i}": ("kxy",) for i, row in _TABLE_A2.items() if row[3] is None},
}
"""Presets whose table leaves a value to the text: name -> the keywords that supply it
(any one of them), read from the tables (``sym1``, ``sym2``: c or zeta; ``asym1``: kxy)."""


def _build(values: dict, overrides: dict, what: str) -> RotorParams:
    unknown = set(overrides) - set(RotorParams.__dataclass_fields__) - {"zeta"}
    if unknown:
        raise TypeError(f"{what}: unknown parameter(s) {sorted(unknown)}")
    zeta = overrides.pop("zeta", None)
    values.update(overrides)
    if zeta is not None:
        if "c" in overrides:
            raise TypeError(f"{what}: give c or zeta, not both")
        values["c"] = 1.0  # placeholder; replaced below from omega_bar
        p = RotorParams(**values)
        values["c"] = float(2.0 * p.m * p.omega_bar * zeta)
    return RotorParams(**values)


def symmetric(i: int, *, literal_kc: bool = False, **overrides) -> RotorParams:
    r"""Symmetric rotor parameter set `i` (1..6) of Table A1.

    **Arguments:**

    - `i`: the set number, 1 to 6.
    - `literal_kc`: read Table A1's kc row literally (kc = 20 k) instead of as
      $\sqrt{k_c/k}$ (kc = 400 k, the default; see the module docstring). For checking the
      paper only.
    - `**overrides`: any `RotorParams` field, or `zeta`. Sets 1 and 2 require `c` (or
      `zeta`): the paper gives their damping in the text only.

    **Returns:** the `RotorParams`.
    """
    if i not in _TABLE_A1:
        raise ValueError(f"presets.symmetric: i must be 1..6 (Table A1), got {i}")
    m, k, c, e, delta, mu, kc_row = _TABLE_A1[i]
    if c is None and "c" not in overrides and "zeta" not in overrides:
        raise TypeError(
            f"presets.symmetric({i}) needs c= (N s/m) or zeta=: Table A1 leaves it to the "
            f"text ({_TEXT_C[i]})"
        )
    kc = kc_row * k if literal_kc else kc_row**2 * k
    values = dict(m=m, kxx=k, kyy=k, kxy=0.0, c=c, e=e, delta=delta, mu=mu, kc=kc)
    return _build(values, dict(overrides), f"presets.symmetric({i})")


def asymmetric(i: int, **overrides) -> RotorParams:
    r"""Asymmetric rotor parameter set `i` (1..4) of Table A2.

    **Arguments:**

    - `i`: the set number, 1 to 4.
    - `**overrides`: any `RotorParams` field, or `zeta`. Set 1 requires `kxy` (N/m): the
      paper varies it in the text (Fig. 16: 0, kyy/4, kyy/2, 4 kyy/5, kyy, 2 kyy).

    Note that set 1's kc = 100 kxx and set 2's kc = 100 kyy are fixed numbers
    (5e7 and 1e8 N/m); overriding kxx or kyy does not change kc.

    **Returns:** the `RotorParams`.
    """
    if i not in _TABLE_A2:
        raise ValueError(f"presets.asymmetric: i must be 1..4 (Table A2), got {i}")
    m, kxx, kyy, kxy, c, e, delta, mu, kc = _TABLE_A2[i]
    if kxy is None and "kxy" not in overrides:
        raise TypeError(
            "presets.asymmetric(1) needs kxy= (N/m): Table A2 leaves it to the text "
            "(Fig. 16 uses kxy/kyy = 0, 1/4, 1/2, 4/5, 1, 2 with kyy = 1e6 N/m)"
        )
    values = dict(m=m, kxx=kxx, kyy=kyy, kxy=kxy, c=c, e=e, delta=delta, mu=mu, kc=kc)
    return _build(values, dict(overrides), f"presets.asymmetric({i})")


def by_name(name: str, **overrides) -> RotorParams:
    """A preset by its short name: ``"sym1"``..``"sym6"``, ``"asym1"``..``"asym4"``."""
    for prefix, factory in (("asym", asymmetric), ("sym", symmetric)):
        if name.startswith(prefix) and name[len(prefix) :].isdigit():
            return factory(int(name[len(prefix) :]), **overrides)
    raise ValueError(f"unknown preset {name!r}: use sym1..sym6 or asym1..asym4")


class PaperCase(NamedTuple):
    """One response case of the paper's section 3.

    **Fields:**

    - `figure`: the figure panel, e.g. "fig4" or "fig15c".
    - `description`: the paper's caption in short.
    - `params`: the `RotorParams`; `speed_ratio`: $n/\\bar\\omega_n$.
    - `paper_response`: what the paper says the response is ("P2", "quasiperiodic",
      "chaotic", ...; "" where the paper shows the case without naming its type).
    - `revolutions`: revolutions to integrate (the paper's 500 or 1500).
    - `x0`: initial state; None is the paper's static deflection.
    """

    figure: str
    description: str
    params: RotorParams
    speed_ratio: float
    paper_response: str
    revolutions: int = 1500
    x0: tuple | None = None


# Supports that are not positive definite (kxy > 0.71 kyy in asymmetric set 1): the linear
# static deflection is a saddle several clearances outside the stator, from which the rotor
# runs off in full annular rub; these cases start from the centred rotor instead.
_CENTRED = (0.0, 0.0, 0.0, 0.0)


# The response cases of section 3: figure panel, the paper's caption in short, the preset
# (`by_name`) and its overrides, n / omega_bar, the paper's verdict.
_CASES = (
    ("fig3", "Period-1 response, PS1, c = 3943.6 (zeta = 0.36)", "sym1", {"c": 3943.6}, 1.54, "P1"),
    ("fig4", "Period-2 response, PS1, c = 4820.0 (zeta = 0.44)", "sym1", {"c": 4820.0}, 1.54, "P2"),
    ("fig5", "Period-3 response, PS1, c = 4381.8 (zeta = 0.4)", "sym1", {"c": 4381.8}, 1.54, "P3"),
    (
        "fig6",
        "Period-12 response, PS1, c = 4321.5 (zeta = 0.3945)",
        "sym1",
        {"c": 4321.5},
        1.54,
        "P12",
    ),
    ("fig7", "Quasiperiodic response, PS3", "sym3", {}, 2.25, "quasiperiodic"),
    ("fig8", "Quasiperiodic response, PS3", "sym3", {}, 2.41, "quasiperiodic"),
    ("fig9a", "Quasiperiodic response, PS6, sqrt(kc/k) = 32.34", "sym6", {}, 2.5, "quasiperiodic"),
    (
        "fig9b",
        "Quasiperiodic response, PS6, sqrt(kc/k) = 66.67",
        "sym6",
        {"kc": 66.67**2 * 2.0e6},
        2.5,
        "quasiperiodic",
    ),
    (
        "fig10",
        "Chaotic response, PS1, c = 4309.5 (zeta = 0.3934)",
        "sym1",
        {"c": 4309.5},
        1.54,
        "chaotic",
    ),
    ("fig11", "Chaotic response, PS4", "sym4", {}, 1.545, "chaotic"),
    ("fig12", "Chaotic response, PS3", "sym3", {}, 1.34, "chaotic"),
    ("fig13", "Chaotic response, asymmetric PS2", "asym2", {}, 2.0, "chaotic"),
    ("fig15a", "PS2, c = 4685.2, with gravity", "sym2", {"c": 4685.2}, 1.5, ""),
    (
        "fig15b",
        "PS2, c = 4685.2, without gravity: no contact",
        "sym2",
        {"c": 4685.2, "g": 0.0},
        1.5,
        "no contact",
    ),
    ("fig15c", "PS2, c = 4685.2, with gravity", "sym2", {"c": 4685.2}, 2.5, "P7"),
    (
        "fig15d",
        "PS2, c = 4685.2, without gravity: fully contacting synchronous",
        "sym2",
        {"c": 4685.2, "g": 0.0},
        2.5,
        "P1",
    ),
    ("fig15e", "PS2, c = 4685.2, with gravity", "sym2", {"c": 4685.2}, 3.5, "quasiperiodic"),
    (
        "fig15f",
        "PS2, c = 4685.2, without gravity",
        "sym2",
        {"c": 4685.2, "g": 0.0},
        3.5,
        "quasiperiodic",
    ),
    ("fig16a", "Asymmetric PS1, kxy = 0", "asym1", {"kxy": 0.0}, 2.0, "P1"),
    ("fig16b", "Asymmetric PS1, kxy = kyy/4", "asym1", {"kxy": 0.25e6}, 2.0, "P1"),
    ("fig16c", "Asymmetric PS1, kxy = kyy/2", "asym1", {"kxy": 0.5e6}, 2.0, "P5"),
)
# Asymmetric set 1 with kxy = ratio * kyy beyond positive definiteness: figure panel,
# kxy / kyy, the paper's verdict; these start from the centred rotor (`_CENTRED`).
_CENTRED_CASES = (("fig16d", 0.8, "quasiperiodic"), ("fig16e", 1.0, ""), ("fig16f", 2.0, "chaotic"))


def paper_cases() -> dict[str, PaperCase]:
    """The response cases of Figs. 3-13, 15 and 16, keyed by figure panel."""
    import warnings

    out = {
        figure: PaperCase(figure, caption, by_name(preset, **overrides), ratio, verdict)
        for figure, caption, preset, overrides, ratio, verdict in _CASES
    }
    with warnings.catch_warnings():  # these supports are knowingly not positive definite
        warnings.simplefilter("ignore", UserWarning)
        for figure, ratio, verdict in _CENTRED_CASES:
            out[figure] = PaperCase(
                figure,
                f"Asymmetric PS1, kxy = {ratio:g} kyy (support not positive definite)",
                asymmetric(1, kxy=ratio * 1.0e6),
                2.0,
                verdict,
                x0=_CENTRED,
            )
    return out
