"""Rubs at several nodes on the command line (`--rotor FILE --rub NAME:K`, issue #37): what
`simulate` and `sweep` write is the library's run of the same `FERotor(elements=(Rub(...,
name=NAME), ...))`, bit for bit, its parameters spelled ``NAME.<field>`` as the library
spells them; the run record repeats the run; bad input is one line on stderr, exit 2."""

import json

import equinox as eqx
import numpy as np
import pytest

import rotorjax as rj
from rotorjax import _cli
from rotorjax._cli import _rotor, _runs
from test_cli_fe import _matrices

# The three-node rotor of tests/test_cli_fe.py (`_matrices`): bearing nodes 0 and 2 on
# support springs, joined by the shaft's springs to a disk node 1.
M_E = 7.5e-4  # kg m
# A seal at the disk and one at a bearing, of different clearances, stiffnesses, frictions.
SEALS = {
    "seal_1": dict(node=1, delta=9e-5, kc=8e8, mu=0.25),
    "seal_2": dict(node=0, delta=2e-4, kc=2e8, mu=0.1),
}
SHORT = dict(revolutions=4, keep=2, samples_per_revolution=8)


def _library_rotor(**changes):
    """The FERotor of `RUB_ARGS`, each seal's fields replaced by `changes` ("seal_1.kc")."""
    elements = []
    for name, seal in SEALS.items():
        fields = {k: changes.get(f"{name}.{k}", v) for k, v in seal.items() if k != "node"}
        elements.append(rj.Rub(seal["node"], **fields, name=name))
    M, K, C, G = _matrices()
    return rj.FERotor(M, K, C, G, elements=tuple(elements), imbalance={1: (M_E, 0.0)})


def _rub_args(*leave_out):
    argv = []
    for name, seal in SEALS.items():
        argv += ["--rub", f"{name}:{seal['node']}"]
        for field in ("delta", "kc", "mu"):
            if f"{name}.{field}" not in leave_out:
                argv += ["--set", f"{name}.{field}={seal[field]!r}"]
    return [*argv, "--imbalance", f"1:{M_E!r}"]


# The run name shows the rubs first (past 120 characters it ends in a digest of the rest).
RUN = "rotor3_seal_1-node1_seal_2-node0_imb1m0.00075p0_seal_1.delta9e-05_seal_1.kc8e+08"


@pytest.fixture(scope="module")
def rotor_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("rubs") / "rotor3.npz"
    np.savez(path, **dict(zip("MKCG", _matrices())))
    return path


def _simulate_argv(path, out):
    argv = ["simulate", "--rotor", str(path), *_rub_args(), "--speed-ratio", "1.5"]
    for name, value in SHORT.items():
        argv += [f"--{name.replace('_', '-')}", str(value)]
    return [*argv, "--out", str(out)]


@pytest.fixture(scope="module")
def two_rub_run(rotor_file):  # simulate's classification compiles the exponents' equations
    """`simulate` of the two-seal rotor: its exit code and run folder."""
    out = rotor_file.parent / "out"
    code = _cli.main(_simulate_argv(rotor_file, out))
    (run,) = out.iterdir()
    return code, run


def _parsed(argv):
    """The arguments `main` runs `argv` with (a run record's repeated)."""
    parser = _cli.build_parser()
    record = _runs.run_record(argv)
    args = parser.parse_args(argv) if record is None else _runs.repeat(parser, argv, *record)
    args.argv = argv
    return args


def test_the_clis_rotor_of_two_rubs_is_the_librarys(rotor_file, tmp_path):
    """The FERotor that `--rub NAME:K` and `--set NAME.<field>=` build is the library's
    rotor of the same elements, leaf for leaf; so is the one its run record rebuilds."""
    args = _parsed(_simulate_argv(rotor_file, tmp_path))
    rotor, given = _rotor.rotor(args)
    assert eqx.tree_equal(rotor, _library_rotor())
    assert _runs.folder_name(args, given).startswith(RUN)
    _runs.write_records(_runs.Run(args, rotor, given, tmp_path))
    again = _parsed(["simulate", "--params", str(tmp_path / "run.json")])
    rebuilt, given_again = _rotor.rotor(again)
    assert eqx.tree_equal(rebuilt, rotor) and given_again == given
    assert _runs.folder_name(again, given_again) == _runs.folder_name(args, given)


def _assert_same_response(loaded, reference):
    for name in ("waveform", "poincare", "final_state", "tau", "speed"):
        np.testing.assert_array_equal(getattr(loaded, name), getattr(reference, name), name)


@pytest.mark.slow  # a two-rub FE rotor's simulation and its exponents (tests above: its rotor)
def test_two_rubs_simulate_is_the_librarys_simulate(two_rub_run):
    code, run = two_rub_run
    assert code == 0 and run.name.startswith(RUN)
    reference = rj.simulate(_library_rotor(), speed_ratio=1.5, **SHORT).check()
    loaded = rj.load(run / "response.nc")
    _assert_same_response(loaded, reference)
    assert [(e.name, e.node) for e in loaded.params.elements] == [
        (name, seal["node"]) for name, seal in SEALS.items()
    ]
    record = json.loads((run / "params.json").read_text())
    expected = {f"{n}.{k}": v for n, s in SEALS.items() for k, v in s.items() if k != "node"}
    unbalance = {"imbalance_1.m_e": M_E, "imbalance_1.phase": 0.0}  # named parameters too
    assert record["params"] == {**expected, "g": 0.0, **unbalance}
    assert record["rotor"]["rubs"] == [{"name": n, "node": s["node"]} for n, s in SEALS.items()]


@pytest.mark.slow  # the simulation above, repeated
def test_a_two_rub_run_record_repeats_it(two_rub_run, tmp_path):
    _, run = two_rub_run
    again = tmp_path / "again"
    assert _cli.main(["simulate", "--params", str(run / "run.json"), "--out", str(again)]) == 0
    _assert_same_response(rj.load(again / run.name / "response.nc"), rj.load(run / "response.nc"))


@pytest.mark.slow  # a two-rub FE sweep's compilation
def test_a_sweep_of_one_rubs_stiffness_is_the_librarys_sweep(rotor_file, tmp_path):
    """`sweep --param seal_1.kc`, seal_1.kc not given (the sweep varies it)."""
    argv = ["sweep", "--rotor", str(rotor_file), *_rub_args("seal_1.kc")]
    argv += ["--param", "seal_1.kc", "--from", "4e8", "--to", "8e8", "--num", "2"]
    argv += ["--speed-ratio", "1.2", "--revolutions", "4", "--keep", "2"]
    assert _cli.main([*argv, "--out", str(tmp_path)]) == 0
    (run,) = tmp_path.iterdir()
    assert run.name.startswith("rotor3_seal_1-node1_seal_2-node0_imb1m0.00075p0_seal_1.delta9e-05")
    loaded = rj.load(run / "sweep.nc")
    reference = rj.sweep(
        _library_rotor(),
        "seal_1.kc",
        np.linspace(4e8, 8e8, 2),
        speed_ratio=1.2,
        revolutions=4,
        keep=2,
        progress=False,
    ).check()
    np.testing.assert_array_equal(loaded.params.parameter("seal_1.kc"), [4e8, 8e8])
    for name in ("poincare", "final_state", "speed", "success"):
        np.testing.assert_array_equal(getattr(loaded, name), getattr(reference, name), name)


def _one_line_exit_2(argv, capsys, out, *words):
    capsys.readouterr()
    assert _cli.main([*argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"rotorjax {argv[0]}: error: "), err
    assert "Traceback" not in err and all(w in lines[0] for w in words), err
    assert not out.exists()


def _misuses(path):
    base = ["simulate", "--rotor", str(path), *_rub_args(), "--speed-ratio", "1.5"]
    sweep = ["sweep", "--rotor", str(path), *_rub_args(), "--speed-ratio", "1.5"]
    return {
        "a rub without its stiffness": (
            ["simulate", "--rotor", str(path), *_rub_args("seal_2.kc"), "--speed-ratio", "1.5"],
            ("--set seal_2.kc=VALUE",),
        ),
        "an unknown rub's field": (
            [*base, "--set", "seal_3.kc=1e7"],
            ("'seal_3.kc'", "seal_1.kc", "seal_2.mu"),
        ),
        "an unknown field of a rub": ([*base, "--set", "seal_1.x=1"], ("'seal_1.x'", "kc")),
        "--rub beside --rub-node": ([*base, "--rub-node", "1"], ("--rub,", "--rub-node")),
        "--stator-offset beside --rub": (
            [*base, "--stator-offset", "1e-5,0"],
            ("--stator-offset", "--rub"),
        ),
        "a rub's node out of range": (
            [
                *base,
                "--rub",
                "seal_3:5",
                "--set",
                "seal_3.delta=1e-4",
                "--set",
                "seal_3.kc=1",
                "--set",
                "seal_3.mu=0",
            ],
            ("--rub", "seal_3", "node 5"),
        ),
        "a rub's name given twice": ([*base, "--rub", "seal_1:2"], ("--rub", "seal_1", "twice")),
        "a rub's bad clearance": (
            [*base, "--set", "seal_1.delta=-1e-4"],
            ("--set seal_1.delta",),
        ),
        "a rub without a name": ([*base, "--rub", "2"], ("--rub", "NAME:K")),
        "half a flexible stator": (
            [*base, "--set", "seal_2.stator_mass=1"],
            ("seal_2.stator_kx", "seal_2.stator_ky"),
        ),
        "a sweep of another rub's stiffness": (
            [*sweep, "--param", "seal_3.kc", "--from", "1", "--to", "2"],
            ("--param", "seal_1.kc", "seal_2.mu", "'seal_3.kc'"),
        ),
        "a sweep of a rigid stator's stiffness": (
            [*sweep, "--param", "seal_1.stator_kx", "--from", "1", "--to", "2"],
            ("--param", "seal_1.kc", "'seal_1.stator_kx'"),
        ),
        "one rub's parameter without its name": (
            [
                "sweep",
                "--rotor",
                str(path),
                *("--rub", "seal_1:1", "--set", "seal_1.delta=9e-5", "--set", "seal_1.kc=8e8"),
                *("--set", "seal_1.mu=0.25", "--param", "kc", "--from", "1", "--to", "2"),
            ],
            ("--param", "seal_1.delta, seal_1.kc, seal_1.mu", "got 'kc'"),
        ),
        "a map of another rub's stiffness": (
            ["map", *sweep[1:-2], "--x", "speed_ratio:1:2:2", "--y", "seal_3.kc:1:2:2"],
            ("--y", "seal_1.kc", "'seal_3.kc'"),
        ),
        "a fit of another rub's stiffness": (
            [
                "identify",
                str(path.with_name("orbit.csv")),
                *sweep[1:-2],
                "--speed",
                "300",
                "--fit",
                "seal_1.kc,seal_3.mu",
            ],
            ("--fit", "'seal_3.mu'", "seal_1.kc", "seal_2.mu"),
        ),
    }


@pytest.mark.parametrize("case", list(_misuses(__import__("pathlib").Path("x.npz"))))
def test_misuse_of_rubs_is_one_line_exit_2(case, rotor_file, tmp_path, capsys):
    t = np.arange(256) * (2 * np.pi / 300 / 64)  # a circular orbit, 4 revolutions at 300 rad/s
    rows = "".join(
        f"{a:.17g},{1e-5 * np.cos(300 * a):.17g},{1e-5 * np.sin(300 * a):.17g}\n" for a in t
    )
    (rotor_file.with_name("orbit.csv")).write_text("t,x,y\n" + rows)
    argv, words = _misuses(rotor_file)[case]
    _one_line_exit_2(argv, capsys, tmp_path / "out", *words)


@pytest.mark.slow  # a two-rub FE rotor's periodic fit
def test_identify_fits_one_rubs_kc_and_mu_beside_the_other(tmp_path):
    """tests/test_fe_elements.py's two seals at the disc of the three-node beam rotor, a
    record of its settled response at the bearing node 0 written as CSV: `identify --fit
    seal_1.kc,seal_1.mu` from kc 50 % high and mu twice the truth gives them back, seal_2
    kept (fit.json)."""
    from test_fe import _beam_rotor_matrices
    from test_fe_elements import SEAL_RECORD_SPEED, seal_record

    speed = SEAL_RECORD_SPEED
    seal_record().to_csv(tmp_path / "bearing.csv")
    np.savez(tmp_path / "beam.npz", **dict(zip("MKCG", _beam_rotor_matrices(3, 1))))
    argv = ["identify", str(tmp_path / "bearing.csv"), "--rotor", str(tmp_path / "beam.npz")]
    argv += ["--rub", "seal_1:1", "--rub", "seal_2:1", "--imbalance", "1:2e-4:0.7"]
    seals = {"seal_1": (2e-5, 1.5e6, 0.2), "seal_2": (2.1e-5, 5e5, 0.05)}
    for name, values in seals.items():
        for field, value in zip(("delta", "kc", "mu"), values):
            argv += ["--set", f"{name}.{field}={value!r}"]
    argv += ["--node", "0", "--speed", repr(speed), "--fit", "seal_1.kc,seal_1.mu"]
    assert _cli.main([*argv, "--out", str(tmp_path / "out")]) == 0
    (run,) = (tmp_path / "out").iterdir()
    assert run.name.startswith("beam_seal_1-node1_seal_2-node1_")
    fit = json.loads((run / "fit.json").read_text())
    assert fit["success"] and set(fit["values"]) == {"seal_1.kc", "seal_1.mu"}
    assert fit["values"]["seal_1.kc"] == pytest.approx(1e6, rel=1e-4)
    assert fit["values"]["seal_1.mu"] == pytest.approx(0.1, rel=1e-4)
    saved = rj.load(run / "fit.nc")
    assert float(saved.params.parameter("seal_2.kc")) == 5e5
