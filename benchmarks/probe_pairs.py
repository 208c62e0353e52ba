"""Several probe pairs and the unbalance in `identify`: interval coverage, width, time.

The record is the independent FE oracle's (`tests/_fe_oracle.py`: SciPy's DOP853 in physical
time, the hard law, rtol 1e-10), the three-node beam rotor of the tests (disc, rub and
unbalance at node 1, bearings at nodes 0 and 2), its stator centre 0.3 delta off the rotor's
(a partial rub, one contact a revolution), settled over 26 revolutions and recorded for 4 at 32
samples a revolution at both bearings. Each seed adds its own Gaussian noise (1 % of delta)
to every probe. Three fits a seed, `method="periodic"`, from kc 50 % high and mu twice the
truth (the unbalance fit: its m_e 30 % high and its phase 0.2 rad off), `search="guess"`,
`polish=1`:

- `one pair`: kc, mu from the pair at node 0;
- `two pairs`: kc, mu from both pairs together;
- `unbalance`: kc, mu, `imbalance_1.m_e`, `imbalance_1.phase` from both pairs.

Each row: the median relative error (absolute for the phase, rad) over the seeds, how many
seeds' 95 % intervals (`Fit.interval`) hold the truth, the median interval width, successes,
and the median wall time (s; compilation in the first seed's). Seed "exact" is the record
without noise.

    PYTHONPATH=. python benchmarks/probe_pairs.py [--seeds 6] [--markdown docs/benchmarks.md]
"""

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

import rotorjax as rj

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
import _fe_oracle  # noqa: E402
from _report import recorded  # noqa: E402

# The case of tests/test_fe_probe_pairs.py: its rotor, the oracle's twin of it, its truth.
from test_fe_probe_pairs import (  # noqa: E402
    BEARINGS,
    DELTA,
    KC,
    M_E,
    MU,
    PHASE,
    SPEED,
    _oracle_rotor,
    _rotor,
)

SETTLE, KEEP, SAMPLES = 30, 4, 32
NOISE = 0.01
UNBALANCE = ("imbalance_1.m_e", "imbalance_1.phase")
TRUTH = {"kc": KC, "mu": MU, UNBALANCE[0]: M_E, UNBALANCE[1]: PHASE}
OPTIONS = dict(method="periodic", search="guess", polish=1, progress=False, rtol=1e-10, atol=1e-15)


def _oracle_columns():
    oracle = _oracle_rotor()
    times = 2 * np.pi / SPEED * ((SETTLE - KEEP) + np.arange(KEEP * SAMPLES) / SAMPLES)
    states, _ = _fe_oracle.integrate(oracle, _fe_oracle.static_state(oracle), times, rtol=1e-10)
    return times, {node: _fe_oracle.node_columns(oracle, states, node) for node in BEARINGS}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=6)
    parser.add_argument("--markdown", default=None)
    args = parser.parse_args(argv)
    times, columns = _oracle_columns()
    guess = _rotor(1.5 * KC, 2 * MU, M_E, PHASE)
    kinds = {
        "one pair": (lambda pairs: pairs[0], guess, ("kc", "mu")),
        "two pairs": (lambda pairs: pairs, guess, ("kc", "mu")),
        "unbalance": (
            lambda pairs: pairs,
            _rotor(1.5 * KC, 2 * MU, 1.3 * M_E, PHASE - 0.2),
            ("kc", "mu", *UNBALANCE),
        ),
    }
    rows = {kind: [] for kind in kinds}
    for seed in ["exact", *range(args.seeds)]:
        noise = 0.0 if seed == "exact" else NOISE
        rng = np.random.default_rng(None if seed == "exact" else seed)
        pairs = [
            rj.Orbit(
                times,
                *(
                    columns[n][:, k] + noise * DELTA * rng.standard_normal(times.size)
                    for k in (0, 2)
                ),
                SPEED,
                node=n,
            )
            for n in BEARINGS
        ]
        for kind, (record, start, fit) in kinds.items():
            began = time.perf_counter()
            result = rj.identify(record(pairs), start, fit, **OPTIONS)
            rows[kind].append((seed, result, time.perf_counter() - began))
    with recorded(args.markdown, "probe_pairs", argv):
        print(
            f"FE oracle, beam rotor, partial rub; bearings {BEARINGS}; {KEEP} revolutions x "
            f"{SAMPLES} samples; noise {NOISE:g} delta; seeds 0..{args.seeds - 1} (+ exact)"
        )
        print(
            f"{'kind':10} {'name':18} {'exact err':>10} {'median err':>11} {'cover':>6} "
            f"{'width':>10} {'success':>8} {'time':>6}"
        )
        for kind, (_, _, fit) in kinds.items():
            exact = rows[kind][0][1]
            noisy = rows[kind][1:]
            for name in fit:
                truth = TRUTH[name]

                def error(f, name=name, truth=truth):
                    value = float(f.params.parameter(name))
                    return value - truth if name == UNBALANCE[1] else value / truth - 1

                held = sum(f.interval(name)[0] < truth < f.interval(name)[1] for _, f, _ in noisy)
                width = statistics.median(np.diff(f.interval(name))[0] for _, f, _ in noisy)
                print(
                    f"{kind:10} {name:18} {error(exact):10.2e} "
                    f"{statistics.median(abs(error(f)) for _, f, _ in noisy):11.2e} "
                    f"{held:>3}/{len(noisy):<2} {width:10.3g} "
                    f"{sum(bool(f.success) for _, f, _ in noisy):>5}/{len(noisy):<2} "
                    f"{statistics.median(t for _, _, t in noisy):6.1f}"
                )


if __name__ == "__main__":
    main()
