"""What ROSS's rub friction does: its force direction, and the orbit it gives, against
Coulomb friction tangential to the contact (rotorjax's `HardContact`).

ROSS 2.3's `Rubbing.compute_rubbing_force` takes the friction force's components from the
absolute values of the normal force's, f |F_k|, with signs set by the sign of
``ydot_x cos(phi) - ydot_y sin(phi) + Omega r``; rotorjax's is mu F_N opposite the contact
point's tangential slip, -mu F_N (-sin(phi), cos(phi)) for a shaft turning at Omega > 0.

1. The direction: ROSS's own function at contact angles phi = 0, 45, ..., 315 degrees
   (a state just beyond the clearance, its velocity negligible against Omega r), the angle
   between its friction force and the tangential one, and its radial share.
2. The orbit: ROSS's rub tutorial (benchmarks/fe.py's case) with friction coefficient 0.3,
   `run_rubbing` at dt, against rotorjax (16 modes, tight tolerances) with mu = 0.3; the
   same difference at mu = 0 is ROSS's own step error at that dt; the excess comes with
   friction (its direction, and ROSS's step error with friction on, not separated here).

    python experiments/fe_ross_friction.py [--dt 5e-5] [--fast] [--out DIR]
"""

import argparse
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

MU = 0.3


def directions(ross_rotor) -> list[str]:
    from ross.faults.rubbing import Rubbing

    import fe  # benchmarks/fe.py: the case

    fault = Rubbing(ross_rotor, fe.NODE, fe.DELTA, fe.KC, 0.0, MU)
    r = 1.5 * fe.DELTA
    print(
        f"1. Friction direction at |u| = 1.5 delta, |velocity| << Omega r, Omega = {fe.SPEED:.1f} rad/s"
    )
    print(f"   {'phi (deg)':>9s} {'angle to tangential (deg)':>26s} {'radial share':>13s}")
    rows = ["| phi (deg) | angle to tangential (deg) | radial share |", "|---|---|---|"]
    for degrees in range(0, 360, 45):
        phi = math.radians(degrees)
        y = np.zeros(12)
        y[:2] = r * math.cos(phi), r * math.sin(phi)
        # A slip far below Omega r (ROSS divides by |ydot|: zero gives NaN).
        ydot = np.zeros(12)
        ydot[:2] = 1e-9
        total = fault.compute_rubbing_force(y, ydot, fe.SPEED)[:2]
        normal = -fe.KC * (r - fe.DELTA) * np.array([math.cos(phi), math.sin(phi)])
        friction = total - normal
        tangential = -np.array([-math.sin(phi), math.cos(phi)])
        cosine = friction @ tangential / np.linalg.norm(friction)
        radial = abs(friction @ np.array([math.cos(phi), math.sin(phi)]))
        angle, share = (
            math.degrees(math.acos(np.clip(cosine, -1, 1))),
            radial / np.linalg.norm(friction),
        )
        print(f"   {degrees:9d} {angle:26.1f} {share:13.2f}")
        rows.append(f"| {degrees} | {angle:.1f} | {share:.2f} |")
    return rows


def orbits(ross_rotor, dt) -> list[str]:
    import jax.numpy as jnp

    import fe  # benchmarks/fe.py: the case
    import rotorjax

    def ours(mu):
        model = rotorjax.FERotor.from_ross(
            ross_rotor,
            fe.SPEED,
            rub_node=fe.NODE,
            delta=fe.DELTA,
            kc=fe.KC,
            mu=mu,
            imbalance={fe.NODE: (fe.UNBALANCE, fe.PHASE)},
            modes=16,
        )
        response = rotorjax.simulate(
            model,
            speed=fe.SPEED,
            revolutions=fe.REVOLUTIONS,
            keep=fe.KEEP,
            samples_per_revolution=fe.SAMPLES,
            x0=jnp.zeros(model.state_size),
            rtol=1e-10,
            atol=1e-15,
        )
        return np.asarray(response.waveform)[:, [0, 2]]

    def theirs(mu):
        period = 2 * math.pi / fe.SPEED
        t = np.arange(0.0, fe.REVOLUTIONS * period - 0.5 * dt, dt)
        result = ross_rotor.run_rubbing(
            n=fe.NODE,
            distance=fe.DELTA,
            contact_stiffness=fe.KC,
            contact_damping=0.0,
            friction_coeff=mu,
            node=[d.n for d in ross_rotor.disk_elements],
            unbalance_magnitude=[fe.UNBALANCE, 0.0],
            unbalance_phase=[fe.PHASE, 0.0],
            speed=fe.SPEED,
            t=t,
        )
        skip = fe.REVOLUTIONS - fe.KEEP
        samples = period * (skip + np.arange(fe.KEEP * fe.SAMPLES) / fe.SAMPLES)
        x = ross_rotor.number_dof * fe.NODE
        return result.yout[np.rint(samples / dt).astype(int)][:, [x, x + 1]]

    def distance(a, b):
        return float(np.max(np.hypot(*(a - b).T))) / fe.DELTA

    ours0, ours1 = ours(0.0), ours(MU)
    theirs0, theirs1 = theirs(0.0), theirs(MU)
    print(f"\n2. Orbits, revolutions {fe.REVOLUTIONS - 1}-{fe.REVOLUTIONS}, max distance / delta")
    print(f"   ROSS (dt = {dt:g} s) vs rotorjax, mu = 0   : {distance(theirs0, ours0):.3f}")
    print(f"   ROSS (dt = {dt:g} s) vs rotorjax, mu = {MU} : {distance(theirs1, ours1):.3f}")
    print(f"   rotorjax mu = {MU} vs mu = 0            : {distance(ours1, ours0):.3f}")
    print(f"   ROSS mu = {MU} vs mu = 0                : {distance(theirs1, theirs0):.3f}")
    radius = lambda xy: np.hypot(*xy.T) / fe.DELTA  # noqa: E731
    print(
        f"   max |u| / delta, mu = {MU}: rotorjax {radius(ours1).max():.3f}, "
        f"ROSS {radius(theirs1).max():.3f}"
    )
    return [
        f"| orbits, revolutions {fe.REVOLUTIONS - 1}-{fe.REVOLUTIONS}, ROSS dt = {dt:g} s | max distance / delta |",
        "|---|---|",
        f"| ROSS vs rotorjax, mu = 0 | {distance(theirs0, ours0):.3f} |",
        f"| ROSS vs rotorjax, mu = {MU} | {distance(theirs1, ours1):.3f} |",
        f"| rotorjax mu = {MU} vs mu = 0 | {distance(ours1, ours0):.3f} |",
        f"| ROSS mu = {MU} vs mu = 0 | {distance(theirs1, theirs0):.3f} |",
    ]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--dt", type=float, default=5e-5)
    parser.add_argument("--fast", action="store_true", help="ROSS at dt = 1e-4 s")
    parser.add_argument("--out", type=Path, default=None, help="also write the tables here")
    args = parser.parse_args(argv)
    import ross

    ross_rotor = ross.rotor_example_with_damping()
    rows = directions(ross_rotor) + [""] + orbits(ross_rotor, 1e-4 if args.fast else args.dt)
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "fe_ross_friction.md").write_text("\n".join(rows) + "\n")
    return 0


if __name__ == "__main__":
    main()
