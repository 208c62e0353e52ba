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

A record that passes may still end in a truthful failure (pure noise, a record the guess
cannot reach): the search runs and the `Fit` says why it failed.
"""

import math

import numpy as np

from .._analysis._orbit import SAMPLING_TOLERANCE, Orbit
from .._integrate._solve import TWO_PI

# A probe whose peak-to-peak reading is below this fraction of delta reads no motion.
STILL = 1e-6
# The coarsest sampling fitted: Nyquist at 8X, the rub's harmonics up to it resolved
# (module docstring).
MIN_SAMPLES_PER_REVOLUTION = 16


def check_record(orbit: Orbit, delta: float) -> None:
    """Refuse (`ValueError`, with the numbers) a record no search can fit: a probe that
    reads no motion, or sampling too coarse to resolve the rub (module docstring).

    **Arguments:** the record `orbit`, the guess's clearance `delta` (m)."""
    ptp = {name: float(np.ptp(np.asarray(u))) for name, u in (("x", orbit.x), ("y", orbit.y))}
    still = [name for name, span in ptp.items() if span <= STILL * delta]
    if still:
        spans = " and ".join(f"{ptp[name]:.3g} m in {name}" for name in still)
        what = "the record is constant" if len(still) == 2 else f"probe {still[0]} is constant"
        raise ValueError(
            f"identify: {what} (peak to peak {spans}, below {STILL:g} delta = "
            f"{STILL * delta:.3g} m): nothing to fit; a rotor driven by its imbalance moves "
            "in x and y every revolution (check the probe channels and their units)"
        )
    per_revolution = orbit.samples_per_revolution
    if per_revolution < MIN_SAMPLES_PER_REVOLUTION * (1 - SAMPLING_TOLERANCE):
        raise ValueError(
            f"identify: the record has {per_revolution:.3g} samples a revolution; at least "
            f"{MIN_SAMPLES_PER_REVOLUTION} are needed to resolve the rub (its harmonics up "
            f"to {MIN_SAMPLES_PER_REVOLUTION // 2}X, the Nyquist frequency of "
            f"{MIN_SAMPLES_PER_REVOLUTION} samples a revolution): record at a sampling rate "
            f"of at least {MIN_SAMPLES_PER_REVOLUTION * float(orbit.speed) / TWO_PI:.4g} Hz"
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
