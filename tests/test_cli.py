"""`rotorjax demo`, the README's main job: the Fig. 4 case as data and a figure."""

import dataclasses
import json

import numpy as np
import pytest
import xarray as xr

import rotorjax
from rotorjax import _cli, presets


def test_demo_writes_the_fig4_period2_data_and_figure(tmp_path, capsys):
    assert _cli.main(["demo", "--revolutions", "200", "--keep", "8", "--out", str(tmp_path)]) == 0
    printed = capsys.readouterr().out
    data = xr.open_dataset(tmp_path / "fig04_period2.nc")
    assert (tmp_path / "fig04_period2.png").stat().st_size > 10_000
    assert str(tmp_path / "fig04_period2.nc") in printed
    poincare = data["poincare"].values / float(data.attrs["params.delta"])
    assert poincare.shape == (8, 4) and data["waveform"].shape == (8 * 128, 4)
    # Period 2: the return points alternate between two distinct states.
    assert np.max(np.abs(poincare[2:] - poincare[:-2])) < 1e-3
    assert np.min(np.abs(poincare[1:] - poincare[:-1]).max(axis=1)) > 0.1
    np.testing.assert_allclose(data["time"] * float(data["speed"]), data["tau"], rtol=1e-14)
    data.close()
    # `rotorjax plot` redraws the saved response: its four panels and its orbit.
    assert _cli.main(["plot", str(tmp_path / "fig04_period2.nc")]) == 0
    for name in ("response", "orbit"):
        assert (tmp_path / f"fig04_period2_{name}.png").stat().st_size > 10_000


def test_plot_refuses_a_file_it_cannot_read(tmp_path, capsys):
    junk = tmp_path / "junk.nc"
    junk.write_bytes(b"not netCDF")
    assert _cli.main(["plot", str(junk)]) == 2
    assert "not a readable netCDF file" in capsys.readouterr().err


# ------------------------------------------------------------------------------------------
# Misuse: one line on stderr, exit code 2, no traceback, no output folder.

MISUSES = {
    "unknown preset": ["sweep", "--preset", "foo", "--from", "0", "--to", "1"],
    "missing orbit file": ["identify", "missing.csv", "--preset", "sym3", "--speed", "100"],
    "sym1 without c or zeta": [
        "sweep",
        "--preset",
        "sym1",
        "--param",
        "speed_ratio",
        "--from",
        "1.3",
        "--to",
        "1.5",
        "--num",
        "2",
    ],
    "asym1 without kxy": ["simulate", "--preset", "asym1", "--speed-ratio", "2"],
    "speed and speed ratio": [
        "simulate",
        "--preset",
        "sym3",
        "--speed",
        "300",
        "--speed-ratio",
        "1.5",
    ],
    "no speed": ["simulate", "--preset", "sym3"],
    "unknown --set name": [
        "simulate",
        "--preset",
        "sym3",
        "--speed-ratio",
        "1.5",
        "--set",
        "stiffness=1",
    ],
    "--set without =": ["simulate", "--preset", "sym3", "--speed-ratio", "1.5", "--set", "kc"],
    "non-numeric --set": [
        "simulate",
        "--preset",
        "sym3",
        "--speed-ratio",
        "1.5",
        "--set",
        "kc=lots",
    ],
    "non-finite --set": ["simulate", "--preset", "sym3", "--speed-ratio", "1.5", "--set", "kc=nan"],
    "negative kc": ["simulate", "--preset", "sym3", "--speed-ratio", "1.5", "--set", "kc=-1"],
    "a bad second --set": [
        "simulate",
        "--preset",
        "sym3",
        "--speed-ratio",
        "1.5",
        "--set",
        "mu=0.1",
        "--set",
        "mu=x",
    ],
    "keep above revolutions": [
        "simulate",
        "--preset",
        "sym3",
        "--speed-ratio",
        "1.5",
        "--revolutions",
        "10",
        "--keep",
        "20",
    ],
    "zero revolutions": [
        "simulate",
        "--preset",
        "sym3",
        "--speed-ratio",
        "1.5",
        "--revolutions",
        "0",
    ],
    "unknown control": ["sweep", "--param", "stiffness", "--from", "0", "--to", "1"],
    "sweep sets the field it varies": [
        "sweep",
        "--preset",
        "asym2",
        "--param",
        "kxx/kyy",
        "--set",
        "kxx=1e5",
        "--from",
        "0.1",
        "--to",
        "1",
    ],
    "speed given to a speed sweep": [
        "sweep",
        "--preset",
        "sym3",
        "--param",
        "speed_ratio",
        "--speed-ratio",
        "2",
        "--from",
        "1",
        "--to",
        "2",
    ],
    "missing --params file": [
        "simulate",
        "--preset",
        "sym3",
        "--speed-ratio",
        "1.5",
        "--params",
        "missing.json",
    ],
    "identify CSV without a speed": ["identify", "ORBIT", "--preset", "sym3"],
    "identify --pair without columns": [
        *("identify", "ORBIT", "--preset", "sym3", "--speed", "100", "--pair", "3:x"),
    ],
    "identify --pair beside --probes": [
        *("identify", "ORBIT", "--preset", "sym3", "--speed", "100", "--pair", "0:x,y"),
        *("--probes", "x:0,y:90"),
    ],
    "identify --pair beside --node": [
        *("identify", "ORBIT", "--preset", "sym3", "--speed", "100", "--pair", "0:x,y"),
        *("--node", "1"),
    ],
    "identify --pair twice at a node": [
        *("identify", "ORBIT", "--preset", "sym3", "--speed", "100", "--pair", "0:x,y"),
        *("--pair", "0:x,y"),
    ],
}


@pytest.mark.parametrize("argv", MISUSES.values(), ids=MISUSES.keys())
def test_misuse_is_one_line_exit_2_and_writes_nothing(argv, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "ORBIT").write_text("t,x,y\n0,0,0\n")
    out = tmp_path / "out"
    assert _cli.main([*argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"rotorjax {argv[0]}: error: "), err
    assert "Traceback" not in err
    assert not out.exists()


@pytest.mark.parametrize(
    "content, words",
    [
        ('{"c": 4820, "stiffness": 1}', "unknown parameter(s) 'stiffness'"),
        ('{"c": "lots"}', "c must be a number"),
        ("[4820]", "JSON object"),
        ("{c: 4820}", "not valid JSON"),
    ],
)
def test_bad_params_file_is_exit_2(content, words, tmp_path, capsys):
    path = tmp_path / "p.json"
    path.write_text(content)
    out = tmp_path / "out"
    argv = ["simulate", "--preset", "sym1", "--speed-ratio", "1.54", "--params", str(path)]
    assert _cli.main([*argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and words in err, err
    assert not out.exists()


def test_preset_choices_are_the_presets_and_required_values_are_named(capsys):
    assert set(presets.NAMES) == {f"sym{i}" for i in range(1, 7)} | {
        f"asym{i}" for i in range(1, 5)
    }
    for name in presets.NAMES:  # REQUIRED names exactly the presets that refuse to build alone
        needs = presets.REQUIRED.get(name)
        if needs is None:
            presets.by_name(name)
        else:
            with pytest.raises(TypeError):
                presets.by_name(name)
            for keyword in needs:
                presets.by_name(name, **{keyword: 0.4 if keyword == "zeta" else 1000.0})
    assert _cli.main(["simulate", "--preset", "sym1", "--speed-ratio", "1.5"]) == 2
    assert "--set c=VALUE or --set zeta=VALUE" in capsys.readouterr().err


def test_version_and_help(capsys):
    assert _cli.main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"rotorjax {rotorjax.__version__}"
    for command in ("demo", "simulate", "sweep", "identify"):
        assert _cli.main([command, "--help"]) == 0
        text = capsys.readouterr().out
        assert f"example:\n  rotorjax {command} " in text
        assert "Exit codes" in text


def test_overrides_params_file_then_set(tmp_path):
    from rotorjax._cli import build_parser
    from rotorjax._cli._rotor import rotor as _rotor

    path = tmp_path / "p.json"
    path.write_text('{"c": 4000, "kc": 8e8, "e": 4e-5}')
    argv = [
        "simulate",
        "--preset",
        "sym1",
        "--speed-ratio",
        "1.5",
        "--params",
        str(path),
        "--set",
        "zeta=0.44",
        "--set",
        "e=6e-5",
        "--set",
        "e=7e-5",
    ]
    params, given = _rotor(build_parser().parse_args(argv))
    assert given == {"zeta": 0.44, "kc": 8e8, "e": 7e-5}  # zeta replaced the file's c
    expected = presets.symmetric(1, zeta=0.44, kc=8e8, e=7e-5)
    for name in ("c", "kc", "e", "m"):
        assert float(getattr(params, name)) == float(getattr(expected, name))


def test_run_names_encode_every_parameter_that_differs_from_the_preset():
    from rotorjax._cli._runs import run_name as _run_name

    assert _run_name("sym3", {}, "ratio1.5") == "sym3_ratio1.5"
    assert _run_name("sym3", {"c": 1341.6}, "ratio1.5") == "sym3_ratio1.5"  # the preset's own
    assert _run_name("sym3", {"g": 0.0, "c": 1000.0}, "x") == "sym3_c1000_g0_x"
    # Values that %g would round alike stay distinct; names never contain a separator.
    assert _run_name("sym1", {"c": 4820.0}) != _run_name("sym1", {"c": 4820.0001})
    assert "/" not in _run_name("asym2", {}, "kxx/kyy")
    fields = ["m", "kxx", "kyy", "kxy", "c", "e", "delta", "mu", "kc", "g"]
    long = _run_name("sym3", {name: 1.000001 + i for i, name in enumerate(fields)})
    assert len(long) <= 120


# ------------------------------------------------------------------------------------------
# Successful runs and numerical failure.


def _simulate(tmp_path, *extra):
    argv = [
        "simulate",
        "--preset",
        "sym1",
        "--speed-ratio",
        "1.54",
        "--revolutions",
        "20",
        "--keep",
        "2",
        "--samples-per-revolution",
        "16",
        "--out",
        str(tmp_path),
        *extra,
    ]
    return _cli.main(argv)


@pytest.mark.slow
def test_simulate_runs_differing_only_in_c_e_or_g_get_distinct_folders(tmp_path, capsys):
    runs = [("c=4820",), ("c=4821",), ("c=4820", "e=4e-5"), ("c=4820", "g=0")]
    for settings in runs:
        argv = [arg for setting in settings for arg in ("--set", setting)]
        assert _simulate(tmp_path, *argv) == 0
    capsys.readouterr()
    folders = sorted(p.name for p in tmp_path.iterdir())
    assert folders == sorted(
        [
            "sym1_c4820_ratio1.54",
            "sym1_c4821_ratio1.54",
            "sym1_c4820_e4e-05_ratio1.54",
            "sym1_c4820_g0_ratio1.54",
        ]
    )
    for folder in folders:
        record = json.loads((tmp_path / folder / "params.json").read_text())
        response = rotorjax.load(tmp_path / folder / "response.nc")
        for name in ("c", "e", "g"):
            assert float(getattr(response.params, name)) == record["params"][name]
        assert response.waveform.shape == (2 * 16, 4)
    assert (
        json.loads((tmp_path / "sym1_c4820_g0_ratio1.54" / "params.json").read_text())["params"][
            "g"
        ]
        == 0.0
    )
    # A run's params.json repeats it: same folder name, same parameters.
    record = tmp_path / "sym1_c4820_e4e-05_ratio1.54" / "params.json"
    again = tmp_path / "again"
    assert _simulate(again, "--params", str(record)) == 0
    assert [p.name for p in again.iterdir()] == ["sym1_c4820_e4e-05_ratio1.54"]


def test_simulate_numerical_failure_is_exit_1(tmp_path, capsys):
    assert _simulate(tmp_path, "--set", "c=4820", "--max-steps", "1") == 1
    err = capsys.readouterr().err
    assert (
        err.strip().splitlines()
        == [
            line
            for line in err.strip().splitlines()
            if line.startswith("rotorjax simulate: error:")
        ]
        and "max_steps" in err
    )
    assert not any(tmp_path.iterdir())  # no data that could pass for a result


def _sweep(out, *extra):
    argv = [
        "sweep",
        "--from",
        "1.5",
        "--to",
        "1.54",
        "--num",
        "2",
        "--revolutions",
        "6",
        "--keep",
        "2",
        "--out",
        str(out),
        *extra,
    ]
    return _cli.main(argv)


@pytest.mark.slow
def test_sweeps_differing_only_in_c_or_zeta_get_distinct_folders(tmp_path, capsys):
    for setting in ("c=4820", "c=4821", "zeta=0.44"):
        assert _sweep(tmp_path, "--preset", "sym1", "--param", "speed_ratio", "--set", setting) == 0
    capsys.readouterr()
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == [f"sym1_{s}_speed_ratio_1.5_1.54_2" for s in ("c4820", "c4821", "zeta0.44")]
    c = {
        name: json.loads((tmp_path / name / "params.json").read_text())["params"]["c"]
        for name in names
    }
    assert c[names[0]] == 4820.0 and c[names[1]] == 4821.0
    assert c[names[2]] == pytest.approx(float(presets.symmetric(1, zeta=0.44).c), rel=1e-15)


@pytest.mark.slow
def test_sweep_of_a_required_value_needs_no_placeholder_fig18(tmp_path, capsys):
    """Fig. 18's control kxy/kyy on asym1, whose kxy the table leaves to the text."""
    argv = [
        "--preset",
        "asym1",
        "--param",
        "kxy/kyy",
        "--x0",
        "centred",
        "--from",
        "0",
        "--to",
        "0.5",
    ]
    assert _sweep(tmp_path, *argv) == 0
    (run,) = tmp_path.iterdir()
    assert run.name == "asym1_kxy-per-kyy_0_0.5_2_ratio2"  # speed ratio 2 by default
    record = json.loads((run / "params.json").read_text())
    assert record["settings"]["speed_ratio"] == 2.0 and record["settings"]["x0"] == "centred"
    data = rotorjax.load(run / "sweep.nc")
    np.testing.assert_allclose(data.values, [0.0, 0.5])


@pytest.mark.slow
def test_sweep_with_failed_members_is_exit_1_and_flags_them(tmp_path, capsys):
    argv = ["--preset", "sym3", "--param", "speed_ratio", "--max-steps", "1"]
    assert _sweep(tmp_path, *argv) == 1
    err = capsys.readouterr().err.strip().splitlines()  # after the progress bar
    assert err[-1] == "rotorjax sweep: error: 2 of 2 members failed (flagged in sweep.nc: success)"
    assert "Traceback" not in "".join(err)
    (run,) = tmp_path.iterdir()
    data = rotorjax.load(run / "sweep.nc")
    assert not np.any(data.success) and np.all(np.isnan(data.poincare))


@pytest.fixture(scope="module")
def orbit_csv(tmp_path_factory):
    """A small synthetic record of the Fig. 4 case (3 revolutions, 16 samples each)."""
    params = presets.symmetric(1, c=4820.0)
    orbit = rotorjax.synthetic_orbit(
        params, 1.54, revolutions=24, keep=3, samples_per_revolution=16
    )
    path = tmp_path_factory.mktemp("orbit") / "orbit.csv"
    orbit.to_csv(path)
    return path, float(orbit.speed)


@pytest.mark.parametrize(
    "content",
    ["", "t,x\n0,1\n", "t,x,y\n0,0,abc\n", b"t,x,y\n\xff\xfe,0,0\n"],
    ids=["empty", "no y column", "not a number", "not UTF-8"],
)
def test_identify_unreadable_orbit_is_exit_2(content, tmp_path, capsys):
    path = tmp_path / "orbit.csv"
    path.write_bytes(content if isinstance(content, bytes) else content.encode())
    out = tmp_path / "out"
    argv = ["identify", str(path), "--preset", "sym3", "--speed", "300", "--out", str(out)]
    assert _cli.main(argv) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "cannot read the orbit" in err, err
    assert not out.exists()


@pytest.mark.parametrize(
    "record, match",
    [
        ("zeros", "the record is constant (peak to peak 0 m in x and 0 m in y"),
        ("coarse", "the record has 8 samples a revolution; at least 16 are needed"),
    ],
)
def test_identify_refuses_a_record_it_cannot_fit_exit_2(record, match, tmp_path, capsys):
    """A record no search can fit (all zero; 8 samples a revolution) is refused before the
    search: one line on stderr, exit 2, no output folder."""
    speed = 562.3
    t = np.arange(20 * 8) * (2 * np.pi / speed / 8)
    if record == "zeros":
        x = y = np.zeros(t.size)
    else:
        x, y = 5e-5 * np.cos(speed * t), 5e-5 * np.sin(speed * t)
    path = tmp_path / "orbit.csv"
    rotorjax.Orbit(t, x, y, speed).to_csv(path)
    out = tmp_path / "out"
    argv = ["identify", str(path), "--preset", "sym1", "--set", "c=4820", "--speed", "562.3"]
    assert _cli.main([*argv, "--probes", "x:45,y:135", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("rotorjax identify: error:") and match in err[0]
    assert not out.exists()


@pytest.mark.slow
def test_identify_failed_fit_is_exit_1_with_its_record(orbit_csv, tmp_path, capsys):
    path, speed = orbit_csv
    argv = [
        "identify",
        str(path),
        "--preset",
        "sym1",
        "--set",
        "c=4820",
        "--speed",
        repr(speed),
        "--max-steps",
        "1",
        "--out",
        str(tmp_path),
    ]
    assert _cli.main(argv) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("rotorjax identify: error: the fit is not a success")
    (run,) = tmp_path.iterdir()
    assert run.name == f"sym1_c4820_orbit_fit-kc-mu_speed{speed!r}"
    record = json.loads((run / "fit.json").read_text())  # standard JSON: no NaN
    assert record["success"] is False and record["reason"]
    assert json.loads((run / "params.json").read_text())["settings"]["max_steps"] == 1


def test_identify_harmonics_for_another_method_is_exit_2(orbit_csv, tmp_path, capsys):
    """`--harmonics` belongs to `--method harmonic_balance`: with another method, the
    library's refusal, one line, exit 2, before any fitting."""
    path, speed = orbit_csv
    argv = ["identify", str(path), "--preset", "sym1", "--set", "c=4820", "--speed", str(speed)]
    out = tmp_path / "out"
    assert _cli.main([*argv, "--method", "periodic", "--harmonics", "40", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "harmonics is for method='harmonic_balance'" in err[0], err


class _Captured(Exception):
    """Raised by a stand-in for `identify`, with what the command line passed it."""


def test_identify_reads_several_probe_pairs_and_passes_the_method(tmp_path, monkeypatch):
    """`--pair NODE:XCOL,YCOL`, repeated: `identify` gets one `Orbit` a pair, each at its
    node with its own columns (read in um here), on the record's one clock; and
    `--method harmonic_balance --harmonics H` reach it as given."""
    speed = 300.0
    t = np.arange(64) * (2 * np.pi / speed / 16)
    columns = {
        "x0": np.cos(speed * t),
        "y0": np.sin(speed * t),
        "x2": 2 * np.cos(speed * t + 0.3),
        "y2": -np.sin(speed * t),
    }
    path = tmp_path / "record.csv"
    rows = ["t," + ",".join(columns)]
    rows += [
        ",".join(f"{v:.17g}" for v in (ti, *(c[i] for c in columns.values())))
        for i, ti in enumerate(t)
    ]
    path.write_text("\n".join(rows) + "\n")
    seen = {}

    def identify(orbit, guess, fit, **kwargs):
        seen.update(orbit=orbit, kwargs=kwargs)
        raise _Captured

    monkeypatch.setattr(rotorjax, "identify", identify)
    argv = ["identify", str(path), "--preset", "sym3", "--speed", str(speed), "--units", "um"]
    argv += ["--pair", "0:x0,y0", "--pair", "2:x2,y2", "--method", "harmonic_balance"]
    with pytest.raises(_Captured):
        _cli.main([*argv, "--harmonics", "24", "--out", str(tmp_path / "out")])
    orbits = seen["orbit"]
    assert [o.node for o in orbits] == [0, 2]
    for o, (x, y) in zip(orbits, (("x0", "y0"), ("x2", "y2"))):
        np.testing.assert_allclose(np.asarray(o.t), t, rtol=1e-12)
        np.testing.assert_allclose(np.asarray(o.x), 1e-6 * columns[x], rtol=1e-12, atol=1e-20)
        np.testing.assert_allclose(np.asarray(o.y), 1e-6 * columns[y], rtol=1e-12, atol=1e-20)
    assert seen["kwargs"]["method"] == "harmonic_balance" and seen["kwargs"]["harmonics"] == 24


def test_out_that_is_a_file_is_exit_2(tmp_path, capsys):
    out = tmp_path / "taken"
    out.write_text("")
    argv = ["simulate", "--preset", "sym3", "--speed-ratio", "1.5", "--out", str(out)]
    assert _cli.main(argv) == 2
    assert "--out" in capsys.readouterr().err


def test_identify_compare_rejects_unknown_law(orbit_csv, tmp_path, capsys):
    path, speed = orbit_csv
    argv = [
        "identify",
        str(path),
        "--preset",
        "sym1",
        "--set",
        "c=4820",
        "--speed",
        repr(speed),
        "--compare",
        "linear,cubic",
        "--out",
        str(tmp_path),
    ]
    assert _cli.main(argv) == 2
    assert "--compare takes two or more distinct laws of linear, hertz" in capsys.readouterr().err


@pytest.mark.slow
def test_identify_compare_ranks_the_generating_law(tmp_path, capsys):
    """The success path of `identify --compare`: a Hertzian record from the independent
    oracle (10 revolutions at 32 samples, 1 % noise) written as CSV; the CLI ranks the
    Hertzian law first, consistent with the noise, kc within 2 % of the truth, and
    compare.json says the same in standard JSON (exit 0)."""
    import _oracle

    params = presets.symmetric(1, c=4820.0)
    kc = 8e8 * (0.1 * float(params.delta)) ** -0.5
    truth = dataclasses.replace(params, kc=params.kc * 0 + kc)
    t, x, y, speed = _oracle.orbit_record(
        truth,
        1.54 * float(params.omega_bar),
        revolutions=50,
        keep=10,
        samples_per_revolution=32,
        noise=0.01,
        seed=5,
        exponent=1.5,
    )
    path = tmp_path / "hertz.csv"
    rotorjax.Orbit(t, x, y, speed).to_csv(path)
    argv = [
        "identify",
        str(path),
        "--preset",
        "sym1",
        "--set",
        "c=4820",
        "--set",
        "mu=0.1",
        "--speed",
        repr(float(speed)),
        "--compare",
        "linear,hertz",
        "--out",
        str(tmp_path / "out"),
    ]
    assert _cli.main(argv) == 0
    assert "best: hertz" in capsys.readouterr().out
    (run,) = (tmp_path / "out").iterdir()
    table = json.loads((run / "compare.json").read_text())
    assert table["best"] == "hertz" and table["ranking"] == ["hertz", "linear"]
    row = table["laws"]["hertz"]
    assert row["consistent"] and row["misfit_ratio"] <= row["misfit_threshold"]
    assert row["values"]["kc"] == pytest.approx(kc, rel=0.02)
    assert table["laws"]["linear"]["bic"] > row["bic"]


@pytest.mark.slow
def test_identify_compare_writes_the_table(orbit_csv, tmp_path, capsys):
    """Both laws fail at a step budget of 1 (exit 1), and compare.json holds both, ranked,
    in standard JSON."""
    path, speed = orbit_csv
    argv = [
        "identify",
        str(path),
        "--preset",
        "sym1",
        "--set",
        "c=4820",
        "--speed",
        repr(speed),
        "--compare",
        "linear,hertz",
        "--max-steps",
        "1",
        "--out",
        str(tmp_path),
    ]
    assert _cli.main(argv) == 1
    captured = capsys.readouterr()
    assert "best:" in captured.out
    assert captured.err.strip().startswith("rotorjax identify: error: no law fitted the record")
    (run,) = tmp_path.iterdir()
    table = json.loads((run / "compare.json").read_text())
    assert set(table["laws"]) == {"linear", "hertz"} and table["success"] is False
    assert all(row["success"] is False and row["reason"] for row in table["laws"].values())
    assert json.loads((run / "params.json").read_text())["settings"]["compare"] == [
        "linear",
        "hertz",
    ]
