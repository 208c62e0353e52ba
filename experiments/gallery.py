"""The README's gallery: the Fig. 4 four-panel response and the Fig. 18 bifurcation diagram,
at full size, written small to docs/gallery/. Regenerate with `python experiments/gallery.py`."""

import warnings

import matplotlib.pyplot as plt
import numpy as np
from _common import HERE, parse_args, run_case, run_sweep

import rotorjax as rj
from rotorjax.plot import response_figure


def main(argv=None):
    args = parse_args(__file__, __doc__, argv)
    gallery = args.out if args.fast else HERE.parent / "docs" / "gallery"
    gallery.mkdir(parents=True, exist_ok=True)
    summary = run_case(rj.presets.paper_cases()["fig4"], args.fast)
    fig = response_figure(summary["response"], classification=summary["rotorjax"])
    fig.savefig(gallery / "fig04_response.png", dpi=60)
    plt.close(fig)

    from fig16_18_cross_coupling import initial_states

    params = rj.presets.asymmetric(1, kxy=0.0)
    ratios = np.linspace(0.0, 2.0, 8 if args.fast else 400)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        result = run_sweep(
            args,
            "fig18",
            params,
            "kxy/kyy",
            ratios,
            speed_ratio=2.0,
            x0=initial_states(params, ratios),
            title="asymmetric set 1, n = 2 ω̄",
        )
    fig = rj.plot.bifurcation_figure(result, coordinate="ux", markersize=0.5)
    fig.set_size_inches(7, 4)
    fig.savefig(gallery / "fig18_bifurcation.png", dpi=70)
    plt.close(fig)
    print(f"wrote the gallery to {gallery}")


if __name__ == "__main__":
    main()
