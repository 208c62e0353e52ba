"""What the choice of interface law does to the dynamics (issue 12; the paper's section 4
asks for "linear versus Hertzian models").

Two diagrams of the paper, each run with the paper's linear law and with a Hertzian law
`HertzContact(exponent=1.5)` matched to it: the same force at the linear case's typical
penetration g0 (the median penetration over the contact samples of the diagram's
reference orbit), k_H = k_c g0^(-1/2). The Hertzian law is softer below g0 and stiffer
above it.

- The PS1 damping sequence at n = 1.54 omega_bar (Figs. 3-6 and 10: P1, P2, P3, P12,
  chaos as c decreases): the five cases and a bifurcation diagram in c; reference Fig. 4.
- Fig. 19: asymmetric set 2 in kxx/kyy at n = 2 omega_bar; reference kxx/kyy = 1.

Writes: the overlay diagrams (PNG, linear black, Hertzian red), the sweeps (npz), and
`contact_laws.md`: the table of response types per case and per diagram value (the period
of the Poincare points, or "aperiodic"), and how often the two laws agree.
"""

import dataclasses

import matplotlib.pyplot as plt
import numpy as np
from _common import parse_args, sweep_sizes

import rotorjax as rj

SEQUENCE = {  # the PS1 damping sequence at n = 1.54 omega_bar: figure -> c (N s/m)
    "fig3": 3943.6,
    "fig4": 4820.0,
    "fig5": 4381.8,
    "fig6": 4321.5,
    "fig10": 4309.5,
}
SPEED_RATIO = 1.54


def typical_penetration(params, speed_ratio, revolutions, x0=None) -> float:
    """Median penetration r - delta (m) over the contact samples of the linear law's orbit."""
    response = rj.simulate(
        params,
        speed_ratio,
        revolutions=revolutions,
        keep=min(20, revolutions),
        samples_per_revolution=256,
        x0=x0,
    ).check()
    r = np.asarray(response.r)
    g = r[r > float(params.delta)] - float(params.delta)
    if g.size == 0:
        raise RuntimeError("the reference orbit does not touch the stator")
    return float(np.median(g))


def matched(params, penetration):
    """The Hertzian law and the parameters with kc matched at `penetration` (m)."""
    law, kc = rj.matched_hertz(params.kc, penetration)
    return law, dataclasses.replace(params, kc=kc)


def response_type(poincare, delta) -> str:
    period = rj.poincare_period(poincare, delta)
    return f"P{int(period)}" if period > 0 else "aperiodic"


def run_cases(args, laws, size):
    rows = []
    for figure, c in SEQUENCE.items():
        row = {"case": figure, "c": c}
        for name, (law, params) in laws.items():
            response = rj.simulate(
                dataclasses.replace(params, c=params.c * 0 + c),
                SPEED_RATIO,
                revolutions=size["revolutions"],
                keep=size["keep"],
                samples_per_revolution=64,
                contact=law,
            ).check()
            row[name] = response_type(response.poincare, float(params.delta))
            row[f"{name} max r/delta"] = float(np.max(np.asarray(response.r)) / float(params.delta))
        rows.append(row)
    return rows


def overlay(args, label, laws, control, values, title, **kw):
    """Sweep both laws over the control; overlay their Poincare points; the types per value."""
    size = sweep_sizes(args.fast, len(values))
    fig, ax = plt.subplots(figsize=(8, 4.5), layout="constrained")
    types = {}
    for (name, (law, params)), colour in zip(laws.items(), ("k", "C3")):
        result = rj.sweep(
            params,
            control,
            values,
            revolutions=size["revolutions"],
            keep=size["keep"],
            contact=law,
            progress=False,
            **kw,
        )
        poincare = np.asarray(result.poincare)
        success = np.asarray(result.success)
        np.savez(
            args.out / f"{label}_{name}.npz",
            values=np.asarray(values),
            poincare=poincare,
            success=success,
            num_steps=np.asarray(result.num_steps),
        )
        delta = float(params.delta)
        types[name] = [
            response_type(p, delta) if ok else "failed" for p, ok in zip(poincare, success)
        ]
        x = np.repeat(np.asarray(values), poincare.shape[1])
        ax.plot(x, poincare[..., 0].ravel() / delta, ".", ms=2, color=colour, alpha=0.7)
        ax.plot([], [], ".", color=colour, label=name)
    ax.set_xlabel({"kxx/kyy": r"$k_{xx}/k_{yy}$", "c": r"$c$ (N s/m)"}.get(control, control))
    ax.set_ylabel(r"$u_x/\delta$ at the Poincaré section")
    ax.set_title(title)
    ax.legend()
    fig.savefig(args.out / f"{label}.png", dpi=110)
    plt.close(fig)
    return types


def table(rows, columns) -> list[str]:
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    for row in rows:
        cells = [f"{row[c]:.4g}" if isinstance(row[c], float) else str(row[c]) for c in columns]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def main(argv=None):
    args = parse_args(__file__, __doc__, argv)
    size = dict(revolutions=200, keep=24) if args.fast else dict(revolutions=1500, keep=96)
    report = ["# Linear versus Hertzian contact (experiments/contact_law_comparison.py)", ""]

    # The PS1 damping sequence, matched at Fig. 4's typical penetration.
    ps1 = rj.presets.symmetric(1, c=SEQUENCE["fig4"])
    g0 = typical_penetration(ps1, SPEED_RATIO, size["revolutions"])
    hertz, ps1_hertz = matched(ps1, g0)
    laws = {"linear": (rj.HardContact(), ps1), "hertz": (hertz, ps1_hertz)}
    report += [
        f"PS1 at n = {SPEED_RATIO} ω̄: Hertzian kc = {float(ps1_hertz.kc):.4g} N/m^1.5, "
        f"matched to kc = {float(ps1.kc):.4g} N/m at g0 = {g0 / float(ps1.delta):.4g} δ "
        "(Fig. 4's median penetration).",
        "",
    ]
    rows = run_cases(args, laws, size)
    report += ["## The damping sequence (Figs. 3-6, 10)", ""]
    report += table(
        rows, ["case", "c", "linear", "hertz", "linear max r/delta", "hertz max r/delta"]
    )
    agree = sum(r["linear"] == r["hertz"] for r in rows)
    report += ["", f"Same response type in {agree} of {len(rows)} cases.", ""]
    c_values = np.linspace(4250.0, 4900.0, 8 if args.fast else 200)
    types = overlay(
        args,
        "damping_overlay",
        laws,
        "c",
        c_values,
        f"PS1, n = {SPEED_RATIO} ω̄: linear (black) and Hertzian (red)",
        speed_ratio=SPEED_RATIO,
    )
    report += _diagram_summary("c (N s/m)", c_values, types)

    # Fig. 19, matched at the symmetric end's typical penetration.
    asym = rj.presets.asymmetric(2)
    g0 = typical_penetration(asym, 2.0, size["revolutions"])
    hertz, asym_hertz = matched(asym, g0)
    laws = {"linear": (rj.HardContact(), asym), "hertz": (hertz, asym_hertz)}
    ratios = np.linspace(0.05, 1.0, 8 if args.fast else 200)
    types = overlay(
        args,
        "fig19_overlay",
        laws,
        "kxx/kyy",
        ratios,
        "Fig. 19, asymmetric set 2, n = 2 ω̄: linear (black) and Hertzian (red)",
        speed_ratio=2.0,
    )
    report += [
        f"Asymmetric set 2 at n = 2 ω̄: matched at g0 = {g0 / float(asym.delta):.4g} δ "
        f"(kxx/kyy = 1), Hertzian kc = {float(asym_hertz.kc):.4g} N/m^1.5.",
        "",
    ]
    report += _diagram_summary("kxx/kyy", ratios, types)
    (args.out / "contact_laws.md").write_text("\n".join(report) + "\n")
    print("\n".join(report))
    print(f"wrote the contact-law comparison to {args.out}")


def _diagram_summary(control, values, types) -> list[str]:
    rows = [
        {control: float(v), "linear": a, "hertz": b} for v, a, b in zip(values, *types.values())
    ]
    shown = rows if len(rows) <= 16 else rows[:: max(1, len(rows) // 16)]
    agree = sum(r["linear"] == r["hertz"] for r in rows)
    lines = [f"## Bifurcation diagram in {control}", ""]
    lines += table(shown, [control, "linear", "hertz"])
    lines += ["", f"Same response type at {agree} of {len(rows)} values.", ""]
    return lines


if __name__ == "__main__":
    main()
