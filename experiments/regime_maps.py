"""Regime maps: the speed x kxx/kyy plane of asymmetric set 2 (Figs. 19-22 are slices of
it) and the speed x damping plane of symmetric set 1 (Figs. 3-6 and 10 are points in it),
every member classified by its period or its largest Lyapunov exponent and the exponent's
uncertainty; and the basins of the two coexisting P1 orbits of PS1 at n = 1.54 ω̄,
ζ = 0.52 (between the folds `continuation` finds).

Full mode writes docs/gallery/regime_asym2_speed_kxx.png, regime_ps1_speed_damping.png
and basins_ps1.png (40 x 40 members, 400 revolutions: 200 transient, 200 averaged, sized
for a shared 2-core machine; edit `n` and `revolutions` in `main` for finer maps) and the summary
regime_maps.md beside them; `--fast` writes 6 x 6 maps of 60 revolutions to the output
folder only.
"""

import matplotlib.pyplot as plt
import numpy as np
from _common import HERE, parse_args

import rotorjax as rj


def _summary(name: str, result) -> list[str]:
    labels = result.classification
    kinds, counts = np.unique(labels, return_counts=True)
    lines = [f"## {name}", "", "| regime | members |", "|---|---|"]
    lines += [f"| {k} | {c} |" for k, c in zip(kinds, counts)]
    return lines + [""]


def _save(args, gallery, stem: str, result, title: str) -> None:
    fig = rj.plot.regime_map(result)
    fig.suptitle(title)
    fig.savefig(gallery / f"{stem}.png", dpi=70 if not args.fast else 50, bbox_inches="tight")
    plt.close(fig)
    np.savez(
        args.out / f"{stem}.npz",
        poincare=np.asarray(result.poincare),
        success=np.asarray(result.success),
        lyapunov=np.asarray(result.lyapunov),
        lyapunov_stderr=np.asarray(result.lyapunov_stderr),
        classification=np.asarray(result.classification, dtype=str),
        x=np.asarray(result.values[0]),
        y=np.asarray(result.values[1]),
    )


def main(argv=None):
    args = parse_args(__file__, __doc__, argv)
    gallery = args.out if args.fast else HERE.parent / "docs" / "gallery"
    gallery.mkdir(parents=True, exist_ok=True)
    n = 6 if args.fast else 40
    revolutions, keep = (60, 30) if args.fast else (400, 200)
    options = dict(
        revolutions=revolutions,
        keep=keep,
        lyapunov=True,
        progress=not args.fast,
        store=args.out / "store-asym2",
    )

    asym2 = rj.sweep(
        rj.presets.asymmetric(2),
        {"speed_ratio": np.linspace(1.0, 3.0, n), "kxx/kyy": np.linspace(0.05, 1.0, n)},
        **options,
    )
    _save(
        args, gallery, "regime_asym2_speed_kxx", asym2, "asymmetric set 2: speed x stiffness ratio"
    )

    options["store"] = args.out / "store-ps1"
    ps1 = rj.presets.symmetric(1, c=4820.0)
    zeta_c = float(ps1.c) / float(ps1.zeta)  # c per unit zeta
    ps1_map = rj.sweep(
        ps1,
        {"speed_ratio": np.linspace(1.2, 1.8, n), "c": zeta_c * np.linspace(0.3, 0.6, n)},
        **options,
    )
    _save(
        args,
        gallery,
        "regime_ps1_speed_damping",
        ps1_map,
        "symmetric set 1: speed x damping (Figs. 3-6, 10 at n = 1.54, c 3944-4820)",
    )

    p = rj.presets.symmetric(1, zeta=0.52)
    axis = np.linspace(-0.9, 0.9, 4 if args.fast else 24) * float(p.delta)
    b = rj.basins(
        p,
        1.54,
        ux=axis,
        uy=axis,
        revolutions=100 if args.fast else 400,
        keep=8,
        progress=not args.fast,
    )
    fig = rj.plot.basin_figure(b)
    fig.savefig(gallery / "basins_ps1.png", dpi=70, bbox_inches="tight")
    plt.close(fig)

    lines = [
        "# Regime maps",
        "",
        f"{n} x {n} members, {revolutions} revolutions ({revolutions - keep} transient).",
        "",
    ]
    lines += _summary("asymmetric set 2, n/ω̄ 1-3 x kxx/kyy 0.05-1", asym2)
    lines += _summary("symmetric set 1, n/ω̄ 1.2-1.8 x ζ 0.3-0.6", ps1_map)
    lines += [
        "## basins, PS1, n = 1.54 ω̄, ζ = 0.52",
        "",
        "| attractor | period | share |",
        "|---|---|---|",
    ]
    lines += [
        f"| {label} | {k} | {share:.2f} |"
        for label, (k, share) in enumerate(
            zip(
                b.attractor_period,
                [b.fractions().get(i, 0.0) for i in range(len(b.attractor_period))],
            )
        )
    ]
    (args.out / "regime_maps.md").write_text("\n".join(lines) + "\n")
    if not args.fast:
        (gallery / "regime_maps.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    print(f"wrote the regime maps to {gallery}")


if __name__ == "__main__":
    main()
