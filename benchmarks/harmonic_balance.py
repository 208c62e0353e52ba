"""Harmonic balance against shooting: convergence in the harmonics H, and time per solve.

For each case, the shooting orbit (`periodic_orbit`, newton_tol 1e-10) with the same contact
law is the reference; `harmonic_balance` is started from its state for each H. Printed per
H: the difference of the states at tau = 0 (max over components / delta), the orbit's
`truncation_error`, the largest distance between the Hill multipliers and shooting's
(paired one to one), both verdicts (stable or not), the Newton steps, and the time of the
solve once compiled (the best of `--repeats`; the first call's, compilation included, in
brackets).

Cases: Fig. 3's P1 (`symmetric(1, c=3943.6)`, n = 1.54 omega_n) with `SmoothContact`
widths 0.5 and 0.2 and the hard law; Fig. 4's (c = 4820) P2 and P1 with the hard law; the
three-node beam rotor of tests/test_fe_periodic.py with an offset stator (one contact a
revolution), full and reduced to 4 modes, with `SmoothContact(0.5)`.

Run: `PYTHONPATH=$PWD python benchmarks/harmonic_balance.py [--cases fig3 fig4 fe]
[--repeats 3] [--markdown docs/harmonic_balance.md]`.
"""

import argparse
import sys
import time
from pathlib import Path

import numpy as np

import rotorjax as rj

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from _report import recorded  # noqa: E402

# The cases of tests/test_harmonic.py: its FE rotor rubbing once a revolution (the stator
# offset by delta / 3), at the speed and tolerances of tests/test_fe_periodic.py.
from test_fe_periodic import SPEED as FE_SPEED  # noqa: E402
from test_fe_periodic import TOLERANCES as FE_TOLERANCES  # noqa: E402
from test_fe_periodic import _matched  # noqa: E402
from test_harmonic import _offset_fe_rotor as fe_rotor  # noqa: E402

RATIO = 1.54


def cases(names):
    fig3 = rj.presets.symmetric(1, c=3943.6)
    fig4 = rj.presets.symmetric(1, c=4820.0)
    smooth = rj.SmoothContact(width=0.5)
    if "fig3" in names:
        yield "Fig. 3 P1, SmoothContact(0.5)", fig3, smooth, 1, (10, 20, 40), {}
        yield "Fig. 3 P1, SmoothContact(0.2)", fig3, rj.SmoothContact(0.2), 1, (10, 20, 40, 80), {}
        yield "Fig. 3 P1, HardContact()", fig3, rj.HardContact(), 1, (10, 20, 40, 80), {}
    if "fig4" in names:
        yield "Fig. 4 P2, HardContact()", fig4, rj.HardContact(), 2, (20, 40, 80), {}
        yield "Fig. 4 P1, HardContact()", fig4, rj.HardContact(), 1, (10, 20, 40, 80), {}
    if "fe" in names:
        options = dict(speed=FE_SPEED, **FE_TOLERANCES)
        yield "beam rotor, SmoothContact(0.5)", fe_rotor(), smooth, 1, (5, 10, 20), options
        yield (
            "beam rotor, 4 modes, SmoothContact(0.5)",
            fe_rotor(4),
            smooth,
            1,
            (5, 10, 20),
            options,
        )


def _run(args) -> int:
    for title, model, law, period, harmonics, options in cases(args.cases):
        speed = options.get("speed")
        ratio = None if speed is not None else RATIO
        start = time.perf_counter()
        reference = rj.periodic_orbit(
            model, ratio, period=period, contact=law, newton_tol=1e-10, settle=100, **options
        )
        shooting = time.perf_counter() - start
        if not bool(reference.success):
            print(f"{title}: shooting failed ({reference.reason})")
            continue
        delta = float(rj._model._rigid.as_model(model).clearance)
        print(
            f"{title}: shooting {shooting:.1f} s (compilation included), max r/delta "
            f"{float(reference.max_radius):.4f}, |multipliers| "
            f"{np.round(np.abs(np.asarray(reference.multipliers))[:4], 4)}, "
            f"stable {bool(reference.stable)}"
        )
        print(
            "     H   |x_HB - x_shoot|/delta   truncation_error   multipliers   stable  steps  s/solve"
        )
        for h in harmonics:
            times = []
            for _ in range(args.repeats):
                start = time.perf_counter()
                orbit = rj.harmonic_balance(
                    model,
                    ratio,
                    speed=speed,
                    period=period,
                    harmonics=h,
                    contact=law,
                    x0=reference.state,
                )
                times.append(time.perf_counter() - start)
            if not bool(orbit.success):
                print(f"  {h:4d}   failed: {orbit.reason}")
                continue
            difference = float(np.max(np.abs(np.asarray(orbit.state - reference.state)))) / delta
            print(
                f"  {h:4d}   {difference:22.2e}   {float(orbit.truncation_error):16.2e}   "
                f"{_matched(orbit.multipliers, reference.multipliers):11.2e}   "
                f"{str(bool(orbit.stable)):6s}  {int(orbit.num_newton_steps):5d}  "
                f"{min(times[1:] or times):.2f} ({times[0]:.1f})",
                flush=True,
            )
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cases", nargs="+", default=["fig3", "fig4", "fe"])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument(
        "--markdown",
        metavar="PATH",
        default=None,
        help="also write the output as this script's section of PATH",
    )
    args = ap.parse_args(argv)
    with recorded(args.markdown, "harmonic_balance", argv):
        return _run(args)


if __name__ == "__main__":
    sys.exit(main())
