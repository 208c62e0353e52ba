r"""What a record must hold before `identify` searches for parameters that fit it.

A search costs minutes: tens of starts screened, a few polished, each evaluation a solve
over the record. A record that no parameter can fit, or that cannot show what the fit
needs, is refused before it (`check_record`), with the numbers that make it unfittable:

- **Motion.** A probe whose reading does not change over the record (an all-zero record,
  a disconnected channel, a constant gap) holds no orbit: a rotor driven by its imbalance
  moves in both x and y every revolution. "Constant" is motion below `STILL` of the
  clearance, far below what a proximity probe resolves (about 1e-3 of a clearance of
  0.1 mm).
- **Sampling.** The rub is an impact once (or a few times) a revolution; its orbit carries
  harmonics of the shaft speed that decay slowly (measured on the two-DOF rotor's partial
  rubs of Fig. 4 and Table A1 set 3, synthetic records at 256 samples a revolution: 2-2.4 %
  of delta rms above 4X, 0.7 % above 8X). A record resolves harmonics below its Nyquist
  frequency, half its samples a revolution; `MIN_SAMPLES_PER_REVOLUTION` = 16 puts
  Nyquist at 8X, so that what the record cannot resolve is below a typical probe noise
  (1-2 % of delta). Coarser records also break what the fit reads off the record
  itself: the noise estimate (`_verdict.noise_level`, sixth differences, which at N
  samples a revolution pass the orbit's first harmonic attenuated only by
  $(2\sin(\pi/N))^6$: 3.5e-3 at 16 samples, 1 at 6), the Newton start's and the shooting
  windows' velocities (cubic fits over a few samples) and the period test's interpolation.
- **Length.** The period test compares the record with itself one period later
  (`_steady.record_period`), so `method="periodic"` needs two periods of the orbit in the
  record; `Orbit` already holds at least `MIN_REVOLUTIONS` = 2 revolutions (period 1), and
  the refusal of a record that does not repeat says the longest period its length can show
  (`period_note`). Multiple shooting needs two windows (`_shooting.shooting_windows`).

**Several probe pairs.** A machine carries an XY probe pair at each bearing; a record of
several pairs is a sequence of `Orbit`s, each at its `node`, sampled on one clock (the same
`t` and `speed`). `probe_record` checks them against the model (`Record`); the fit's
residual holds every pair's samples, each in delta as one pair's.

A record that passes may still end in a truthful failure (pure noise, a record the guess
cannot reach): the search runs and the `Fit` says why it failed.
"""

import math
from collections.abc import Sequence

import numpy as np

from .._analysis._orbit import SAMPLING_TOLERANCE, Orbit
from .._integrate._solve import TWO_PI
from .._model._interface import AbstractModel

# A probe whose peak-to-peak reading is below this fraction of delta reads no motion.
STILL = 1e-6
# The coarsest sampling fitted: Nyquist at 8X, the rub's harmonics up to it resolved
# (module docstring).
MIN_SAMPLES_PER_REVOLUTION = 16


def check_record(orbit: "Orbit | Record", delta: float) -> None:
    """Refuse (`ValueError`, with the numbers) a record no search can fit: a probe that
    reads no motion, or sampling too coarse to resolve the rub (module docstring).

    **Arguments:** the record `orbit` (an `Orbit` or a `Record`), the guess's clearance
    `delta` (m)."""
    orbit = as_record(orbit)
    for i, pair in enumerate(orbit.pairs):
        _check_motion(pair, delta, "" if len(orbit.pairs) == 1 else f" at orbit[{i}]")
    per_revolution = orbit.samples_per_revolution
    if per_revolution < MIN_SAMPLES_PER_REVOLUTION * (1 - SAMPLING_TOLERANCE):
        raise ValueError(
            f"identify: the record has {per_revolution:.3g} samples a revolution; at least "
            f"{MIN_SAMPLES_PER_REVOLUTION} are needed to resolve the rub (its harmonics up "
            f"to {MIN_SAMPLES_PER_REVOLUTION // 2}X, the Nyquist frequency of "
            f"{MIN_SAMPLES_PER_REVOLUTION} samples a revolution): record at a sampling rate "
            f"of at least {MIN_SAMPLES_PER_REVOLUTION * float(orbit.speed) / TWO_PI:.4g} Hz"
        )


def _check_motion(pair: Orbit, delta: float, where: str) -> None:
    """Refuse a probe pair one of whose probes reads no motion (`STILL`); `where` names the
    pair in a record of several ('' for one)."""
    ptp = {name: float(np.ptp(np.asarray(u))) for name, u in (("x", pair.x), ("y", pair.y))}
    still = [name for name, span in ptp.items() if span <= STILL * delta]
    if still:
        spans = " and ".join(f"{ptp[name]:.3g} m in {name}" for name in still)
        what = "the record is constant" if len(still) == 2 else f"probe {still[0]} is constant"
        raise ValueError(
            f"identify: {what}{where} (peak to peak {spans}, below {STILL:g} delta = "
            f"{STILL * delta:.3g} m): nothing to fit; a rotor driven by its imbalance moves "
            "in x and y every revolution (check the probe channels and their units)"
        )


def period_note(orbit: Orbit, longest: int) -> str:
    """Words on the longest period (revolutions) the record's length lets the period test
    show, where that is below `longest`; '' otherwise."""
    testable = math.floor(orbit.revolutions / 2 + 1e-9)
    if testable >= longest:
        return ""
    return (
        f"; the record spans {orbit.revolutions:.3g} revolutions, so it can show a period of "
        f"at most {testable} (the test compares it with itself one period later: two periods "
        f"are needed; a record of {2 * longest} revolutions shows periods up to {longest})"
    )


class Record:
    """The probe pairs of one record at the nodes they read, on one clock: what every stage
    of `identify` reads (`probe_record` builds it).

    `pairs`: the `Orbit`s; `nodes`: the node each reads (None: the model's observed node,
    for a one-node model or `identify(node=None)`). `t`, `tau`, `speed`,
    `samples_per_revolution`, `revolutions` are the shared clock's; `x`, `y` the first
    pair's (the pair the model is observed at: the equation-error estimate and the
    free-flight test read it); `xy` every pair's $(x, y)$ (m), shape (samples, 2 pairs),
    the columns `x, y` of each pair in order; `rows` the same as (2 pairs, samples)."""

    def __init__(self, pairs: Sequence[Orbit], nodes: Sequence[int | None]):
        self.pairs, self.nodes = tuple(pairs), tuple(nodes)
        first = self.pairs[0]
        self.t, self.tau, self.speed = first.t, first.tau, first.speed
        self.x, self.y = first.x, first.y
        self.samples_per_revolution = first.samples_per_revolution
        self.revolutions = first.revolutions

    @property
    def xy(self) -> np.ndarray:
        return np.concatenate(
            [np.stack([np.asarray(o.x), np.asarray(o.y)], -1) for o in self.pairs], -1
        )

    @property
    def rows(self) -> np.ndarray:
        return np.concatenate([np.stack([np.asarray(o.x), np.asarray(o.y)]) for o in self.pairs])


def as_record(orbit) -> Record:
    """`orbit` as a `Record`: a `Record` itself, or an `Orbit` as the one probe pair of one
    (at its `node`), unchecked against any model."""
    return orbit if isinstance(orbit, Record) else Record((orbit,), (orbit.node,))


def probe_record(orbit, model: AbstractModel, node, caller: str = "identify") -> Record:
    """The checked `Record` of `orbit` (an `Orbit`, or a sequence of them: one probe pair a
    node) for `model` (the guess as a model); `node`: `identify`'s, the node of a pair whose
    `Orbit.node` is None.

    **Raises:** `TypeError` for anything but orbits; `ValueError` for an empty sequence, a
    node outside the model's [0, nodes - 1], two pairs at one node, a pair's node that
    disagrees with `node`, and pairs not on one clock (their `t` or `speed` differ)."""
    single = isinstance(orbit, Orbit)
    if not single and (isinstance(orbit, (str, bytes)) or not isinstance(orbit, Sequence)):
        raise TypeError(
            f"{caller}: orbit must be a rotorjax.Orbit or a sequence of them (one probe pair a "
            f"node), got {type(orbit).__name__}"
        )
    pairs = (orbit,) if single else tuple(orbit)
    if not pairs:
        raise ValueError(
            f"{caller}: orbit must hold at least one probe pair, got an empty {type(orbit).__name__}"
        )
    for i, pair in enumerate(pairs):
        if not isinstance(pair, Orbit):
            raise TypeError(
                f"{caller}: orbit[{i}] must be a rotorjax.Orbit, got {type(pair).__name__}"
            )
    if node is not None and (isinstance(node, bool) or not isinstance(node, (int, np.integer))):
        raise ValueError(f"{caller}: node must be None or an integer, got {node!r}")
    name = (lambda i: "orbit") if single else (lambda i: f"orbit[{i}]")
    nodes = []
    for i, pair in enumerate(pairs):
        own = pair.node
        if own is not None and node is not None and own != node:
            raise ValueError(
                f"{caller}: {name(i)}.node is {own} but node={node}: give the node once (on the "
                "Orbit, or node= for a pair without one)"
            )
        resolved = own if own is not None else node
        # A one-node model's node= is refused with its reason by `identify` itself.
        checked = own if model.nodes == 1 else resolved
        if checked is not None and not 0 <= checked < model.nodes:
            given = "node" if own is None else f"{name(i)}.node"
            raise ValueError(
                f"{caller}: {given} must be in [0, {model.nodes - 1}] (the guess's "
                f"{type(model.public).__name__} has {model.nodes} node"
                f"{'s' if model.nodes > 1 else ''}), got {checked}"
            )
        # A one-node model's pair reads its one node, the model's observed node.
        nodes.append(None if model.nodes == 1 else resolved)
    for i, n in enumerate(nodes):
        if n in nodes[:i]:
            where = "its one node" if model.nodes == 1 else f"node {n}"
            raise ValueError(
                f"{caller}: orbit[{nodes.index(n)}] and orbit[{i}] are both probe pairs at "
                f"{where}: one pair a node"
            )
    first = pairs[0]
    for i, pair in enumerate(pairs[1:], 1):
        if np.asarray(pair.t).shape != np.asarray(first.t).shape:
            raise ValueError(
                f"{caller}: orbit[{i}] has {np.size(pair.t)} samples, orbit[0] "
                f"{np.size(first.t)}: the probe pairs of one record share one clock (the same t)"
            )
        if not np.array_equal(np.asarray(pair.t), np.asarray(first.t)):
            raise ValueError(
                f"{caller}: orbit[{i}].t differs from orbit[0].t: the probe pairs of one record "
                "share one clock (the same sample times)"
            )
        if float(pair.speed) != float(first.speed):
            raise ValueError(
                f"{caller}: orbit[{i}].speed = {float(pair.speed):.6g} rad/s, orbit[0].speed = "
                f"{float(first.speed):.6g}: the probe pairs of one record share one speed"
            )
    return Record(pairs, nodes)
