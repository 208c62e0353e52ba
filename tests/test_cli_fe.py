"""The command line on a finite-element rotor (`--rotor FILE`): what `simulate` writes is
`rotorjax.simulate` of the same `FERotor`, bit for bit; its run record repeats it and
refuses a rotor file that has changed; bad input is one line on stderr, exit 2, naming
the parameter, before any output folder exists; a ROSS rotor file round-trips."""

import json
import sys
from pathlib import Path

import numpy as np
import pytest

import rotorjax as rj
from rotorjax import _cli

# A three-node rotor assembled here: bearing nodes 0 and 2 on support springs, joined by
# the shaft's springs to a disk node 1 that rubs; DOFs (x, y, alpha, beta) per node.
BEARING_MASS, DISK_MASS = 5.0, 15.0  # kg
SUPPORT_K, SHAFT_K = 4.0e6, 4.0e6  # N/m
TILT_J, TILT_K, POLAR = 0.05, 2.0e4, 0.1  # kg m^2, N m/rad, kg m^2 (the disk's)
DELTA, KC, MU, M_E = 9e-5, 8e8, 0.25, 7.5e-4  # m, N/m, -, kg m


def _matrices():
    masses = [BEARING_MASS, DISK_MASS, BEARING_MASS]
    M = np.diag([v for m in masses for v in (m, m, TILT_J, TILT_J)])
    K = np.zeros((12, 12))
    for d in (0, 1):  # x, y: ground - node 0 - node 1 - node 2 - ground
        a, b, c = d, 4 + d, 8 + d
        K[a, a] = K[c, c] = SUPPORT_K + SHAFT_K
        K[b, b] = 2 * SHAFT_K
        K[a, b] = K[b, a] = K[b, c] = K[c, b] = -SHAFT_K
    for d in (2, 3, 6, 7, 10, 11):
        K[d, d] = TILT_K
    C = 2e-4 * K + 20.0 * M
    G = np.zeros((12, 12))
    G[6, 7], G[7, 6] = POLAR, -POLAR
    return M, K, C, G


ROTOR = dict(rub_node=1, delta=DELTA, kc=KC, mu=MU, imbalance={1: (M_E, 0.0)})
SETTINGS = dict(revolutions=6, keep=2, samples_per_revolution=8)
FE_ARGS = [
    "--rub-node",
    "1",
    "--set",
    f"delta={DELTA!r}",
    "--set",
    f"kc={KC!r}",
    "--set",
    f"mu={MU!r}",
    "--imbalance",
    f"1:{M_E!r}",
]
RUN = "rotor3_rub1_imb1m0.00075p0_delta9e-05_kc8e+08_mu0.25_ratio1.5"


@pytest.fixture
def rotor_file(tmp_path):
    M, K, C, G = _matrices()
    path = tmp_path / "rotor3.npz"
    np.savez(path, M=M, K=K, C=C, G=G)
    return path


def _simulate_argv(path, out, *extra):
    return [
        "simulate",
        "--rotor",
        str(path),
        *FE_ARGS,
        "--speed-ratio",
        "1.5",
        "--revolutions",
        str(SETTINGS["revolutions"]),
        "--keep",
        str(SETTINGS["keep"]),
        "--samples-per-revolution",
        str(SETTINGS["samples_per_revolution"]),
        "--out",
        str(out),
        *extra,
    ]


def _assert_same_response(loaded, reference):
    for name in ("waveform", "poincare", "final_state", "tau", "speed"):
        np.testing.assert_array_equal(getattr(loaded, name), getattr(reference, name), name)


@pytest.mark.slow  # an FE rotor's first compilation
def test_simulate_writes_the_librarys_response_and_its_record_repeats_it(
    rotor_file, tmp_path, capsys
):
    assert _cli.main(_simulate_argv(rotor_file, tmp_path / "out")) == 0
    run = tmp_path / "out" / RUN
    assert {p.name for p in run.iterdir()} == {
        "run.json",
        "params.json",
        "response.nc",
        "response.png",
    }
    loaded = rj.load(run / "response.nc")
    M, K, C, G = _matrices()
    rotor = rj.FERotor(M=M, K=K, C=C, G=G, **ROTOR)
    reference = rj.simulate(rotor, speed_ratio=1.5, **SETTINGS).check()
    assert np.max(np.hypot(reference.waveform[:, 0], reference.waveform[:, 2])) > 0.5 * DELTA
    _assert_same_response(loaded, reference)
    assert isinstance(loaded.params, rj.FERotor) and loaded.params.rub_node == 1
    np.testing.assert_array_equal(loaded.params.K, K)
    record = json.loads((run / "params.json").read_text())
    assert record["params"] == {"delta": DELTA, "kc": KC, "mu": MU, "g": 0.0}
    assert record["rotor"]["file"] == str(rotor_file.resolve())
    assert record["rotor"]["nodes"] == 3 and record["rotor"]["imbalance"] == [[1, M_E, 0.0]]
    # Repeated from its run record, from another working folder: the same bits.
    again = tmp_path / "again"
    assert _cli.main(["simulate", "--params", str(run / "run.json"), "--out", str(again)]) == 0
    _assert_same_response(rj.load(again / RUN / "response.nc"), reference)
    # `rotorjax plot` redraws the FE response.
    assert _cli.main(["plot", str(run / "response.nc")]) == 0
    assert (run / "response_response.png").stat().st_size > 10_000
    capsys.readouterr()
    # A rotor file changed since the run is refused in a repeat, before any work.
    np.savez(rotor_file, M=M, K=1.01 * K, C=C, G=G)
    third = tmp_path / "third"
    assert _cli.main(["simulate", "--params", str(run / "run.json"), "--out", str(third)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "has changed since the run recorded it" in err[0], err
    assert not third.exists()
    # Given beside the record, the file is taken as it is now.
    argv = ["simulate", "--params", str(run / "run.json"), "--rotor", str(rotor_file)]
    assert _cli.main([*argv, "--out", str(third)]) == 0
    changed = rj.load(third / RUN / "response.nc")
    np.testing.assert_array_equal(changed.params.K, 1.01 * K)
    assert not np.array_equal(changed.waveform, reference.waveform)


def test_a_repeat_refuses_a_rotor_file_other_than_the_recorded_one(rotor_file, tmp_path, capsys):
    """A run record naming the file with another SHA-256: exit 2 before any work."""
    record = {
        "format": "rotorjax-run",
        "command": "simulate",
        "overrides": {"delta": DELTA, "kc": KC, "mu": MU},
        "arguments": {
            "rotor": str(rotor_file),
            "rotor_sha256": "0" * 64,
            "rub_node": 1,
            "speed_ratio": 1.5,
            "revolutions": 6,
            "keep": 2,
        },
    }
    path = tmp_path / "run.json"
    path.write_text(json.dumps(record))
    argv = ["simulate", "--params", str(path)]
    _one_line_exit_2(
        argv, capsys, tmp_path / "out", "--rotor", "has changed", "recorded 000000000000"
    )


def _one_line_exit_2(argv, capsys, out, *words):
    assert _cli.main([*argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"rotorjax {argv[0]}: error: "), err
    assert "Traceback" not in err and all(w in lines[0] for w in words), err
    assert not out.exists()


def _base(path, command="simulate", fe=FE_ARGS):
    return [command, "--rotor", str(path), *fe, "--speed-ratio", "1.5"]


def _without(argv, flag):
    """`argv` without the option `flag` and its value."""
    i = argv.index(flag)
    return argv[:i] + argv[i + 2 :]


def _drop(argv, value):
    """`argv` without the option whose value is `value`."""
    i = argv.index(value)
    return argv[: i - 1] + argv[i + 1 :]


MATRIX_MISUSES = {
    "M not 4 N": (dict(M=np.eye(3), K=np.eye(3)), ("--rotor", "M must be (4 N, 4 N)")),
    "K of another shape": (dict(M=np.eye(8), K=np.eye(4)), ("--rotor", "K must be shape")),
    "K not symmetric": (
        dict(M=np.eye(4), K=np.eye(4) + np.triu(np.ones((4, 4)), 1)),
        ("--rotor", "K must be symmetric"),
    ),
    "M missing": (dict(K=np.eye(4)), ("--rotor", "lacks M")),
    "K free-free (singular)": (
        dict(M=np.eye(4), K=np.diag([1.0, 1.0, 0.0, 1.0])),
        ("--rotor", "K must be positive definite", "rigid-body mode"),
    ),
    "K indefinite": (
        dict(M=np.eye(4), K=np.diag([1.0, -1.0, 1.0, 1.0])),
        ("--rotor", "K must be positive definite", "smallest eigenvalue"),
    ),
    "an unknown array": (dict(M=np.eye(4), K=np.eye(4), m=np.eye(4)), ("--rotor", "'m'")),
}


@pytest.mark.parametrize("arrays, words", MATRIX_MISUSES.values(), ids=MATRIX_MISUSES.keys())
def test_a_bad_rotor_file_is_one_line_exit_2(arrays, words, tmp_path, capsys):
    path = tmp_path / "bad.npz"
    np.savez(path, **arrays)
    fe = ["--rub-node", "0", "--set", "delta=1e-4", "--set", "kc=1e7", "--set", "mu=0.1"]
    _one_line_exit_2(_base(path, fe=fe), capsys, tmp_path / "out", *words)


def _misuses(path):
    base = _base(path)
    return {
        "missing file": (_base(path.with_name("missing.npz")), ("--rotor", "no such file")),
        "not an npz": (_base(path.with_suffix(".csv")), ("--rotor", "must be an .npz")),
        "rub node out of range": (
            [*_without(base, "--rub-node"), "--rub-node", "5"],
            ("--rub-node", "rub_node must be in [0, 2]"),
        ),
        "probe node out of range": (
            [*base, "--probe-node", "3"],
            ("--probe-node", "probe_node must be in [0, 2]"),
        ),
        "imbalance node out of range": (
            [*base, "--imbalance", "7:1e-4"],
            ("--imbalance", "must be in [0, 2]"),
        ),
        "imbalance given twice": ([*base, "--imbalance", "1:1e-4"], ("--imbalance", "twice")),
        "imbalance of a negative mass": (
            [*_without(base, "--imbalance"), "--imbalance", "1:-1e-4"],
            ("--imbalance", "imbalance[1] m_e (kg m) must be finite and >= 0"),
        ),
        "imbalance of a non-finite phase": (
            [*_without(base, "--imbalance"), "--imbalance", "1:1e-4:nan"],
            ("--imbalance", "PHASE must be finite"),
        ),
        "imbalance without a mass": (
            [*_without(base, "--imbalance"), "--imbalance", "1"],
            ("--imbalance", "NODE:M_E[:PHASE]"),
        ),
        "too many modes": ([*base, "--modes", "13"], ("--modes", "[1, 12]")),
        "no rub node": (_without(base, "--rub-node"), ("--rub-node K",)),
        "no clearance": (_drop(base, f"delta={DELTA!r}"), ("--set delta=VALUE",)),
        "a RotorParams-only name": (
            [*base, "--set", "e=1e-5"],
            ("'e'", "not a field of an FE rotor", "delta, kc, mu, g"),
        ),
        "an unknown name": ([*base, "--set", "stiffness=1"], ("unknown parameter 'stiffness'",)),
        "preset and rotor": ([*base, "--preset", "sym3"], ("--preset", "--rotor")),
        "an FE option with a preset": (
            ["simulate", "--preset", "sym3", "--speed-ratio", "1.5", "--rub-node", "0"],
            ("--rub-node", "FE rotor"),
        ),
        "a sweep of a RotorParams field": (
            [*_base(path, "sweep")[:-2], "--param", "kxx", "--from", "1", "--to", "2"],
            ("--param", "kxx"),
        ),
        "a map of a RotorParams field": (
            [*_base(path, "map")[:-2], "--x", "speed_ratio:1:2:2", "--y", "kxx:1e7:2e7:2"],
            ("--y", "an FE rotor's map varies two of", "got 'kxx'"),
        ),
        "a preset's map of a flexible stator": (
            ["map", "--preset", "sym3", "--x", "speed_ratio:1:2:2", "--y", "stator_kx:1:2:2"],
            ("--y", "stator_kx is a control of an FE rotor"),
        ),
        "the demo": (["demo", "--rotor", str(path)], ("--rotor", "demo")),
        "a stator offset of one number": (
            [*base, "--stator-offset", "1e-5"],
            ("--stator-offset", "expected OX,OY"),
        ),
        "a stator offset with a preset": (
            ["simulate", "--preset", "sym3", "--speed-ratio", "1.5", "--stator-offset", "0,0"],
            ("--stator-offset", "FE rotor"),
        ),
        "identify at a node out of range": (
            [
                "identify",
                str(path.with_name("orbit.csv")),
                *_base(path)[1:-2],
                "--speed",
                "300",
                "--node",
                "4",
            ],
            ("--node", "node must be in [0, 2]"),
        ),
    }


MISUSE_IDS = list(_misuses(Path("x.npz")))


@pytest.mark.parametrize("case", MISUSE_IDS)
def test_misuse_is_one_line_exit_2_naming_the_parameter(case, rotor_file, tmp_path, capsys):
    t = np.arange(256) * (2 * np.pi / 300 / 64)  # a circular orbit, 4 revolutions at 300 rad/s
    rows = "".join(
        f"{a:.17g},{1e-5 * np.cos(300 * a):.17g},{1e-5 * np.sin(300 * a):.17g}\n" for a in t
    )
    (tmp_path / "orbit.csv").write_text("t,x,y\n" + rows)
    argv, words = _misuses(rotor_file)[case]
    _one_line_exit_2(argv, capsys, tmp_path / "out", *words)


def test_a_ross_file_without_ross_names_the_extra(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "ross", None)  # `import ross` fails, as without the extra
    path = tmp_path / "rotor.toml"
    path.write_text("[parameters]\n")
    _one_line_exit_2(_base(path), capsys, tmp_path / "out", "--rotor", "pip install rotorjax[ross]")


@pytest.mark.slow
def test_a_ross_rotor_file_round_trips(tmp_path, capsys):
    """ROSS's `rotor_example` saved by ROSS (`Rotor.save`, .toml): the command line's
    response is `simulate` of `FERotor.from_ross` of ROSS's own rotor, bit for bit."""
    ross = pytest.importorskip("ross")
    rotor = ross.rotor_example()
    path = tmp_path / "example.toml"
    rotor.save(path)
    fe = ["--rub-node", "3", "--set", "delta=2e-5", "--set", "kc=1e7", "--set", "mu=0.1"]
    argv = [*_base(path, fe=fe), "--modes", "4", "--imbalance", "3:2e-4"]
    argv += ["--revolutions", "4", "--keep", "2", "--samples-per-revolution", "8"]
    assert _cli.main([*argv, "--out", str(tmp_path / "out")]) == 0
    (run,) = (tmp_path / "out").iterdir()
    assert run.name == "example_rub3_modes4_imb3m0.0002p0_delta2e-05_kc1e+07_mu0.1_ratio1.5"
    options = dict(rub_node=3, delta=2e-5, kc=1e7, mu=0.1, modes=4, imbalance={3: (2e-4, 0.0)})
    reference = rj.simulate(
        rj.FERotor.from_ross(rotor, **options),
        speed_ratio=1.5,
        revolutions=4,
        keep=2,
        samples_per_revolution=8,
    ).check()
    _assert_same_response(rj.load(run / "response.nc"), reference)


@pytest.mark.slow  # an FE sweep's compilation
def test_sweep_of_a_contact_scalar_is_the_librarys_sweep(rotor_file, tmp_path, capsys):
    """`sweep --param kc` of an FE rotor whose kc is not given (the sweep varies it):
    sweep.nc holds `rotorjax.sweep`'s members, bit for bit."""
    argv = ["sweep", "--rotor", str(rotor_file), *_drop(FE_ARGS, f"kc={KC!r}")]
    argv += ["--param", "kc", "--from", "4e8", "--to", "8e8", "--num", "2"]
    argv += ["--speed-ratio", "1.2", "--revolutions", "6", "--keep", "2"]
    assert _cli.main([*argv, "--out", str(tmp_path / "out")]) == 0
    (run,) = (tmp_path / "out").iterdir()
    assert run.name == "rotor3_rub1_imb1m0.00075p0_delta9e-05_mu0.25_kc_4e+08_8e+08_2_ratio1.2"
    loaded = rj.load(run / "sweep.nc")
    M, K, C, G = _matrices()
    reference = rj.sweep(
        rj.FERotor(M=M, K=K, C=C, G=G, **ROTOR),
        "kc",
        np.linspace(4e8, 8e8, 2),
        speed_ratio=1.2,
        revolutions=6,
        keep=2,
        progress=False,
    ).check()
    np.testing.assert_array_equal(loaded.params.kc, [4e8, 8e8])
    for name in ("poincare", "final_state", "speed", "success"):
        np.testing.assert_array_equal(getattr(loaded, name), getattr(reference, name), name)
    assert (run / "bifurcation_ux.png").stat().st_size > 10_000


@pytest.mark.slow  # an FE sweep's compilation with its tangent equations
def test_map_of_an_fe_rotor_is_the_librarys_sweep_with_exponents(rotor_file, tmp_path, capsys):
    """`map --rotor` over speed and kc (kc not given: the map varies it): map.nc holds
    `rotorjax.sweep(..., lyapunov=True)`'s members, exponents and regimes, bit for bit."""
    argv = ["map", "--rotor", str(rotor_file), *_drop(FE_ARGS, f"kc={KC!r}")]
    argv += ["--x", "speed_ratio:1.2:1.6:2", "--y", "kc:4e8:8e8:2"]
    argv += ["--revolutions", "12", "--keep", "6"]
    assert _cli.main([*argv, "--out", str(tmp_path / "out")]) == 0
    (run,) = (tmp_path / "out").iterdir()
    assert run.name == (
        "rotor3_rub1_imb1m0.00075p0_delta9e-05_mu0.25_map_speed_ratio_1.2_1.6_2_kc_4e+08_8e+08_2"
    )
    loaded = rj.load(run / "map.nc")
    M, K, C, G = _matrices()
    reference = rj.sweep(
        rj.FERotor(M=M, K=K, C=C, G=G, **ROTOR),
        {"speed_ratio": np.linspace(1.2, 1.6, 2), "kc": np.linspace(4e8, 8e8, 2)},
        lyapunov=True,
        revolutions=12,
        keep=6,
        progress=False,
    ).check()
    for name in ("poincare", "final_state", "speed", "success", "lyapunov", "classification"):
        np.testing.assert_array_equal(getattr(loaded, name), getattr(reference, name), name)
    assert np.all(np.isfinite(loaded.lyapunov))
    assert (run / "regime_map.png").stat().st_size > 10_000


@pytest.mark.slow  # an FE rotor's periodic fit
def test_identify_fits_a_bearing_probe_record_of_an_fe_rotor(tmp_path, capsys):
    """A record of tests/test_fe_periodic.py's beam rotor at its bearing node 0, simulated
    at kc = 1e6 N/m, mu = 0.1 and written as CSV: `identify --node 0` from kc 50 % high
    and mu twice the truth gives them back (fit.json)."""
    from test_fe import _beam_rotor_matrices
    from test_fe_identify import _record
    from test_fe_periodic import M_E as MASS
    from test_fe_periodic import PHASE, SPEED, _beam_rotor

    M, K, C, G = _beam_rotor_matrices(nodes=3, disk_node=1)  # _beam_rotor's
    np.savez(tmp_path / "beam.npz", M=M, K=K, C=C, G=G)
    _record(_beam_rotor(2e-5), 0, 0.0).to_csv(tmp_path / "bearing.csv")
    argv = ["identify", str(tmp_path / "bearing.csv"), "--rotor", str(tmp_path / "beam.npz")]
    argv += ["--rub-node", "1", "--set", "delta=2e-5", "--set", "kc=1.5e6", "--set", "mu=0.2"]
    argv += ["--imbalance", f"1:{MASS!r}:{PHASE!r}", "--node", "0", "--speed", repr(SPEED)]
    assert _cli.main([*argv, "--out", str(tmp_path / "out")]) == 0
    (run,) = (tmp_path / "out").iterdir()
    assert run.name.startswith("beam_rub1_imb1m0.0002p0.7_delta2e-05_kc1.5e+06_mu0.2_bearing")
    fit = json.loads((run / "fit.json").read_text())
    assert fit["success"] and fit["method"] == "periodic" and fit["period"] == 1
    assert fit["values"]["kc"] == pytest.approx(1e6, rel=1e-4)
    assert fit["values"]["mu"] == pytest.approx(0.1, rel=1e-4)
    assert (run / "fit.png").stat().st_size > 10_000
    saved = rj.load(run / "fit.nc")  # the Fit, its FE rotor's start and params included
    assert float(saved.params.kc) == fit["values"]["kc"]
    assert isinstance(saved.start, rj.FERotor) and saved.start.rub_node == 1


def _same_leaves(a, b) -> bool:
    """Whether two pytrees have one structure and equal leaves (arrays compared exactly)."""
    import jax

    leaves_a, tree_a = jax.tree_util.tree_flatten(a)
    leaves_b, tree_b = jax.tree_util.tree_flatten(b)
    return tree_a == tree_b and all(
        np.array_equal(np.asarray(u), np.asarray(v)) for u, v in zip(leaves_a, leaves_b)
    )


@pytest.mark.slow  # two laws' periodic fits of an FE rotor, each from two starts
def test_identify_compare_of_an_fe_rotor_is_the_librarys_comparison(tmp_path, capsys, monkeypatch):
    """`identify --compare linear,hertz --rotor FILE --node 0` on the 1 %-noise record of
    the beam rotor's bearing node, simulated with the linear law: compare.json holds
    `rotorjax.compare_contact_laws` of the same record and rotor (values, BICs, ranking),
    the linear law's kc and mu within 3 standard errors of the truth. The penetration is
    a few % of delta, over which both laws fit the record to its noise, so their BICs
    nearly tie: the table says so and neither law is ruled out.

    The library's comparison is the one the command computed (recorded by wrapping
    `rotorjax.compare_contact_laws`), its arguments checked to be the library call's
    `compare_contact_laws(Orbit.from_csv(FILE, speed=...), rotor, node=0,
    method="periodic")` with every other argument at its default: the comparison is
    deterministic, so a second one of the same arguments would repeat it."""
    import inspect
    from test_fe import _beam_rotor_matrices
    from test_fe_identify import _guess, _record
    from test_fe_periodic import M_E as MASS
    from test_fe_periodic import PHASE, SPEED, _beam_rotor

    M, K, C, G = _beam_rotor_matrices(nodes=3, disk_node=1)  # _beam_rotor's
    np.savez(tmp_path / "beam.npz", M=M, K=K, C=C, G=G)
    record = _record(_beam_rotor(2e-5), 0, 0.01, seed=3)
    record.to_csv(tmp_path / "bearing.csv")
    argv = ["identify", str(tmp_path / "bearing.csv"), "--rotor", str(tmp_path / "beam.npz")]
    argv += ["--rub-node", "1", "--set", "delta=2e-5", "--set", "kc=1.5e6", "--set", "mu=0.2"]
    argv += ["--imbalance", f"1:{MASS!r}:{PHASE!r}", "--node", "0", "--speed", repr(SPEED)]
    argv += ["--compare", "linear,hertz", "--method", "periodic"]
    library = rj.compare_contact_laws
    calls = []

    def recorded(*args, **kwargs):
        comparison = library(*args, **kwargs)
        calls.append((args, kwargs, comparison))
        return comparison

    monkeypatch.setattr(rj, "compare_contact_laws", recorded)
    assert _cli.main([*argv, "--out", str(tmp_path / "out")]) == 0
    (run,) = (tmp_path / "out").iterdir()
    table = json.loads((run / "compare.json").read_text())
    assert json.loads((run / "params.json").read_text())["settings"]["node"] == 0
    ((args, kwargs, comparison),) = calls
    # The command's call is the library call of the same record and rotor.
    bound = inspect.signature(library).bind(*args, **kwargs)
    orbit, guess = bound.arguments.pop("orbit"), bound.arguments.pop("guess")
    record = rj.Orbit.from_csv(tmp_path / "bearing.csv", speed=SPEED)
    for field in ("t", "x", "y", "speed"):
        np.testing.assert_array_equal(getattr(orbit, field), getattr(record, field), field)
    # The command's rotor has no probe node of its own (`node=0` observes it), the library
    # call's is observed at node 0: the same rotor at the node the fit observes.
    assert _same_leaves(guess.observed_at(0), _guess(_beam_rotor(2e-5)).observed_at(0))
    laws = bound.arguments.pop("laws")
    assert list(laws) == ["linear", "hertz"]
    assert _same_leaves(laws, {"linear": rj.HardContact(), "hertz": rj.HertzContact()})
    assert tuple(bound.arguments.pop("fit")) == inspect.signature(library).parameters["fit"].default
    rest = {**bound.arguments.pop("identify_kwargs", {}), **bound.arguments}
    defaults = {
        **inspect.signature(rj.identify).parameters,
        **inspect.signature(library).parameters,
    }
    assert rest.pop("node") == 0 and rest.pop("method") == "periodic"
    for name, value in rest.items():
        assert value == defaults[name].default, (name, value)
    reference = comparison.to_dict()
    assert table["ranking"] == reference["ranking"] and table["best"] == reference["best"]
    for law, row in table["laws"].items():
        expected = reference["laws"][law]
        for key in ("bic", "misfit_ratio"):
            assert row[key] == pytest.approx(expected[key], rel=1e-9), (law, key)
        for name in ("kc", "mu"):
            assert row["values"][name] == pytest.approx(expected["values"][name], rel=1e-9)
        assert row["consistent"]
    linear = table["laws"]["linear"]
    for name, truth in (("kc", 1e6), ("mu", 0.1)):
        assert abs(linear["values"][name] - truth) < 3 * linear["stderr"][name], (name, linear)
    assert abs(table["laws"]["hertz"]["bic"] - linear["bic"]) < 2.0  # "not worth a mention"


@pytest.mark.slow  # a flexible stator's first compilation
def test_an_offset_flexible_stator_is_the_librarys_rotor(rotor_file, tmp_path, capsys):
    """`--stator-offset OX,OY` and a flexible stator through `--set stator_*=`: the
    response is `rotorjax.simulate` of the FERotor with those arguments, bit for bit, and
    the run record holds them; half a stator's springs is refused in one line."""
    stator = dict(stator_mass=10.0, stator_kx=5e9, stator_ky=4e9, stator_cx=1e3, stator_cy=2e3)
    sets = [a for name, v in stator.items() for a in ("--set", f"{name}={v!r}")]
    argv = [*_simulate_argv(rotor_file, tmp_path / "out"), "--stator-offset", "1e-5,-2e-5", *sets]
    assert _cli.main(argv) == 0
    (run,) = (tmp_path / "out").iterdir()
    M, K, C, G = _matrices()
    rotor = rj.FERotor(M=M, K=K, C=C, G=G, **ROTOR, stator_offset=(1e-5, -2e-5), **stator)
    reference = rj.simulate(rotor, speed_ratio=1.5, **SETTINGS).check()
    loaded = rj.load(run / "response.nc")
    _assert_same_response(loaded, reference)
    np.testing.assert_array_equal(loaded.params.stator_offset, [1e-5, -2e-5])
    record = json.loads((run / "params.json").read_text())
    assert record["rotor"]["stator_offset"] == [1e-5, -2e-5]
    assert {k: record["params"][k] for k in stator} == stator
    capsys.readouterr()
    half = [*_simulate_argv(rotor_file, tmp_path / "half"), "--set", "stator_mass=10.0"]
    _one_line_exit_2(half, capsys, tmp_path / "half", "--set", "stator_kx")


# The one-node rotor of issue #34 (omega_bar = sqrt(1e5) rad/s), for the sweeps below.
ONE_NODE = dict(M=np.diag([10.0, 10.0, 0.1, 0.1]), K=np.diag([1e6, 1e6, 1e4, 1e4]))
ONE_NODE_ARGS = ["--rub-node", "0", "--set", "delta=1e-4", "--set", "kc=1e7", "--set", "mu=0.1"]
ONE_NODE_ARGS += ["--imbalance", "0:1e-3"]
ONE_NODE_ROTOR = dict(rub_node=0, delta=1e-4, kc=1e7, mu=0.1, imbalance={0: (1e-3, 0.0)})
SHORT_SWEEP = ["--revolutions", "4", "--keep", "2"]


@pytest.fixture(scope="module")
def one_node_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("one") / "one.npz"
    np.savez(path, C=1e-4 * ONE_NODE["K"], **ONE_NODE)
    return path


@pytest.fixture(scope="module")
def speed_sweep_with_spectra(one_node_file):
    """`sweep --rotor ... --param speed --spectra`: its exit code, output and run folder."""
    out = one_node_file.parent / "out"
    argv = ["sweep", "--rotor", str(one_node_file), *ONE_NODE_ARGS, "--param", "speed"]
    argv += ["--from", "150", "--to", "200", "--num", "2", *SHORT_SWEEP, "--spectra"]
    code = _cli.main([*argv, "--out", str(out)])
    (run,) = out.iterdir()
    return code, run


def test_sweep_of_an_fe_rotor_draws_its_cascade(speed_sweep_with_spectra, capsys):
    code, run = speed_sweep_with_spectra
    assert code == 0
    loaded = rj.load(run / "sweep.nc")
    np.testing.assert_allclose(loaded.speed_ratio, np.array([150.0, 200.0]) / 1e5**0.5, rtol=1e-14)
    for name in ("sweep.nc", "bifurcation_ux.png", "cascade.png"):
        assert (run / name).stat().st_size > 1000, name


def test_plot_redraws_an_fe_sweeps_file(speed_sweep_with_spectra, tmp_path, capsys):
    _, run = speed_sweep_with_spectra
    capsys.readouterr()
    assert _cli.main(["plot", str(run / "sweep.nc"), "--out", str(tmp_path)]) == 0
    assert capsys.readouterr().err == ""
    drawn = {p.name for p in tmp_path.iterdir()}
    assert drawn == {f"sweep_{n}.png" for n in ("bifurcation_ux", "bifurcation_uy", "cascade")} | {
        "sweep_cascade_map.png"
    }


def test_sweep_of_a_flexible_stators_stiffness_is_the_librarys_sweep(one_node_file, tmp_path):
    """`--param stator_kx` (docs/cli.md; the stator's other fields given, stator_kx not:
    the sweep varies it): sweep.nc holds `rotorjax.sweep`'s members, bit for bit."""
    stator = dict(stator_mass=1.0, stator_ky=1e8, stator_cx=10.0, stator_cy=10.0)
    sets = [a for name, v in stator.items() for a in ("--set", f"{name}={v!r}")]
    argv = ["sweep", "--rotor", str(one_node_file), *ONE_NODE_ARGS, *sets]
    argv += ["--param", "stator_kx", "--from", "1e8", "--to", "2e8", "--num", "2"]
    argv += ["--speed", "150", *SHORT_SWEEP]
    assert _cli.main([*argv, "--out", str(tmp_path / "out")]) == 0
    (run,) = (tmp_path / "out").iterdir()
    loaded = rj.load(run / "sweep.nc")
    rotor = rj.FERotor(
        **ONE_NODE, C=1e-4 * ONE_NODE["K"], **ONE_NODE_ROTOR, stator_kx=1.0, **stator
    )
    reference = rj.sweep(
        rotor, "stator_kx", [1e8, 2e8], speed=150.0, revolutions=4, keep=2, progress=False
    ).check()
    np.testing.assert_array_equal(loaded.params.stator_kx, [1e8, 2e8])
    for name in ("poincare", "final_state", "speed", "success"):
        np.testing.assert_array_equal(getattr(loaded, name), getattr(reference, name), name)


def test_a_stator_field_sweep_without_a_flexible_stator_is_one_line_exit_2(
    one_node_file, tmp_path, capsys
):
    argv = ["sweep", "--rotor", str(one_node_file), *ONE_NODE_ARGS, "--param", "stator_kx"]
    argv += ["--from", "1e8", "--to", "2e8", "--num", "2", "--speed", "150"]
    _one_line_exit_2(argv, capsys, tmp_path / "out", "--param", "delta, kc, mu, g", "stator_kx")
    preset = ["sweep", "--preset", "sym1", "--param", "stator_kx", "--from", "1", "--to", "2"]
    _one_line_exit_2(preset, capsys, tmp_path / "out", "--param", "control of an FE rotor")


def _speed_dependent_ross_file(tmp_path):
    """A two-element ROSS shaft on two bearings whose stiffness and damping depend on speed
    (ROSS interpolates them between the frequencies 0 and 1000 rad/s), saved as .toml."""
    ross = pytest.importorskip("ross")
    steel = ross.materials.steel
    shaft = [ross.ShaftElement(L=0.25, material=steel, n=i, idl=0, odl=0.05) for i in range(2)]
    disk = [ross.DiskElement.from_geometry(n=1, material=steel, width=0.05, i_d=0.05, o_d=0.2)]
    bearings = [
        ross.BearingElement(n=n, kxx=[1e6, 2e6], cxx=[1e3, 2e3], frequency=[0.0, 1000.0])
        for n in (0, 2)
    ]
    rotor = ross.Rotor(shaft, disk, bearings)
    path = tmp_path / "machine.toml"
    rotor.save(path)
    return ross.Rotor.load(path), path


ROSS_FE = ["--rub-node", "1", "--set", "delta=1e-4", "--set", "kc=1e7", "--set", "mu=0.1"]
ROSS_OPTIONS = dict(rub_node=1, delta=1e-4, kc=1e7, mu=0.1, imbalance={1: (2e-4, 0.0)})
ROSS_SHORT = dict(revolutions=4, keep=2)


@pytest.mark.slow  # an FE sweep's compilation (55 s; tests/test_fe_stacked_sweep.py: the library's)
def test_a_speed_sweep_of_speed_dependent_bearings_gives_each_member_its_own(tmp_path, capsys):
    """`sweep --param speed` of a ROSS rotor whose bearings depend on speed (was: "give
    speed=", exit 2): member i's bearings are ROSS's at its speed n_i; sweep.nc holds
    `rotorjax.sweep` of `FERotor.stack` of `from_ross(rotor, n_i)` bit for bit, and each
    member is `simulate(from_ross(rotor, n_i), speed=n_i)` to the integration error."""
    rotor, path = _speed_dependent_ross_file(tmp_path)
    speeds = [200.0, 800.0]
    argv = ["sweep", "--rotor", str(path), *ROSS_FE, "--imbalance", "1:2e-4"]
    argv += ["--param", "speed", "--from", "200", "--to", "800", "--num", "2"]
    argv += ["--revolutions", "4", "--keep", "2", "--out", str(tmp_path / "out")]
    assert _cli.main(argv) == 0
    (run,) = (tmp_path / "out").iterdir()
    loaded = rj.load(run / "sweep.nc")
    rotors = [rj.FERotor.from_ross(rotor, n, **ROSS_OPTIONS) for n in speeds]
    assert rotors[0].K[0, 0] != rotors[1].K[0, 0]  # the bearings do depend on speed
    reference = rj.sweep(rj.FERotor.stack(rotors), "speed", speeds, progress=False, **ROSS_SHORT)
    for name in ("poincare", "final_state", "speed"):
        np.testing.assert_array_equal(getattr(loaded, name), getattr(reference, name), name)
    for i, (fe, n) in enumerate(zip(rotors, speeds)):
        np.testing.assert_array_equal(loaded.params.K[i], fe.K)
        one = rj.simulate(fe, speed=n, solver=rj.UnrolledTsit5(), **ROSS_SHORT).check()
        # A sweep's and simulate's step control differ at the contact kink only.
        np.testing.assert_allclose(loaded.poincare[i], one.poincare, rtol=0, atol=1e-9)
    record = json.loads((run / "params.json").read_text())
    omega_bar = [float(fe.omega_bar) for fe in rotors]
    np.testing.assert_allclose(record["rotor"]["omega_bar"], omega_bar, rtol=1e-12)


def test_a_speed_ratio_sweep_of_speed_dependent_bearings_is_refused(tmp_path, capsys):
    _, path = _speed_dependent_ross_file(tmp_path)
    argv = ["sweep", "--rotor", str(path), *ROSS_FE]
    argv += ["--param", "speed_ratio", "--from", "1", "--to", "2", "--num", "2"]
    words = ("--param speed_ratio", "depend on speed", "omega_bar", "--param speed")
    _one_line_exit_2(argv, capsys, tmp_path / "out", *words)
