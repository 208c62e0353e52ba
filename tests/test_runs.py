"""Command-line runs: no run overwrites another's results unless asked (`--force`), a run
record repeats a run bit for bit, and an output folder or a `--params` file that cannot
work is refused in one line (exit 2) before any computation."""

import json

import numpy as np
import pytest

import rotorjax
from rotorjax import _cli
from rotorjax._cli import _runs

BASE = [
    "simulate",
    "--preset",
    "sym1",
    "--set",
    "c=4820",
    "--speed-ratio",
    "1.54",
    "--samples-per-revolution",
    "16",
]
RUN = "sym1_c4820_ratio1.54"


def _one_line(capsys, *words):
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("rotorjax "), err
    assert "Traceback" not in err and all(w in err for w in words), err
    return lines[0]


def _orbit_file(path):
    """A circular orbit at 300 rad/s, 4 revolutions of 64 samples, as a CSV."""
    t = np.arange(256) * (2 * np.pi / 300 / 64)
    rows = "".join(
        f"{a:.17g},{1e-5 * np.cos(300 * a):.17g},{1e-5 * np.sin(300 * a):.17g}\n" for a in t
    )
    path.write_text("t,x,y\n" + rows)


class _Computed(Exception):
    pass


@pytest.fixture
def no_compute(monkeypatch):
    """Any computation (simulate, sweep, identify) fails the test."""

    def refuse(*args, **kwargs):
        raise _Computed

    for name in ("simulate", "sweep", "identify", "compare_contact_laws"):
        monkeypatch.setattr(rotorjax, name, refuse)
    monkeypatch.setattr(rotorjax._batch._sweep, "sweep", refuse)


@pytest.mark.slow
def test_second_run_into_the_same_folder_is_refused_and_force_replaces(tmp_path, capsys):
    out = str(tmp_path)
    assert _cli.main([*BASE, "--revolutions", "10", "--keep", "2", "--out", out]) == 0
    run = tmp_path / RUN
    before = {p.name: p.read_bytes() for p in run.iterdir()}
    assert {"run.json", "params.json", "response.nc", "response.png"} <= set(before)
    capsys.readouterr()
    other = [*BASE, "--revolutions", "12", "--keep", "3", "--x0", "centred", "--out", out]
    assert _cli.main(other) == 2
    _one_line(capsys, "already holds the results", "--force", str(run))
    assert {p.name: p.read_bytes() for p in run.iterdir()} == before  # untouched
    assert _cli.main([*other, "--force"]) == 0
    assert rotorjax.load(run / "response.nc").poincare.shape == (3, 4)
    assert json.loads((run / "run.json").read_text())["arguments"]["x0"] == "centred"


@pytest.mark.parametrize("record", ["run.json", "params.json"])
def test_a_run_record_repeats_the_run_bit_for_bit(tmp_path, capsys, record):
    first = tmp_path / "first"
    argv = [*BASE, "--revolutions", "12", "--keep", "3", "--x0", "centred", "--out", str(first)]
    assert _cli.main(argv) == 0
    again = tmp_path / "again"
    # Only the record and a new place: revolutions, keep, x0 and samples come from it.
    assert _cli.main(["simulate", "--params", str(first / RUN / record), "--out", str(again)]) == 0
    a, b = (rotorjax.load(folder / RUN / "response.nc") for folder in (first, again))
    for name in ("waveform", "poincare", "final_state", "tau"):
        assert np.array_equal(np.asarray(getattr(a, name)), np.asarray(getattr(b, name)))
    records = [json.loads((f / RUN / "run.json").read_text()) for f in (first, again)]
    assert records[0]["arguments"] == records[1]["arguments"]
    assert records[0]["overrides"] == records[1]["overrides"] == {"c": 4820.0}
    # Repeating into the original folder would replace its results: refused.
    capsys.readouterr()
    assert _cli.main(["simulate", "--params", str(first / RUN / record), "--out", str(first)]) == 2
    _one_line(capsys, "--force")


def test_options_beside_a_run_record_override_it(tmp_path, no_compute):
    run = tmp_path / RUN
    run.mkdir()
    recorded = {
        "revolutions": 12,
        "keep": 3,
        "x0": "centred",
        "samples_per_revolution": 16,
        "preset": "sym1",
        "speed_ratio": 1.54,
        "speed": None,
        "max_steps": 4000,
    }
    (run / "run.json").write_text(
        json.dumps(
            {
                "format": "rotorjax-run",
                "command": "simulate",
                "argv": [],
                "overrides": {"c": 4820.0},
                "arguments": recorded,
            }
        )
    )
    args = _runs.repeat(
        _cli.build_parser(),
        ["simulate", "--params", str(run / "run.json"), "--keep", "4", "--speed", "300"],
        str(run / "run.json"),
        json.loads((run / "run.json").read_text()),
    )
    assert (args.revolutions, args.keep, args.x0, args.speed) == (12, 4, "centred", 300.0)
    assert args.speed_ratio is None  # the record's speed ratio gives way to --speed
    assert args.set == [("c", 4820.0)]


COMMANDS = {
    "simulate": [*BASE],
    "sweep": [
        "sweep",
        "--preset",
        "sym1",
        "--set",
        "c=4820",
        "--param",
        "speed_ratio",
        "--from",
        "1.5",
        "--to",
        "1.54",
        "--num",
        "2",
    ],
    "map": ["map", "--preset", "asym2", "--x", "speed_ratio:1:2:2", "--y", "kxx/kyy:0.5:1:2"],
    "identify": ["identify", "ORBIT", "--preset", "sym3", "--speed", "300"],
    "demo": ["demo"],
}


@pytest.mark.parametrize("command", COMMANDS)
def test_every_command_refuses_a_folder_with_results(
    command, tmp_path, monkeypatch, capsys, no_compute
):
    monkeypatch.chdir(tmp_path)
    _orbit_file(tmp_path / "ORBIT")
    folders = []
    check = _runs.check_out
    monkeypatch.setattr(_runs, "check_out", lambda path: (folders.append(path), check(path)))
    argv = [*COMMANDS[command], "--out", str(tmp_path / "out")]
    with pytest.raises(_Computed):  # the folder is free: the command computes
        _cli.main(argv)
    (folder,) = set(folders)
    assert not (tmp_path / "out").exists()  # the check left nothing behind
    folder.mkdir(parents=True)
    result = "fig04_period2.nc" if command == "demo" else "params.json"
    (folder / result).write_text("an earlier run's")
    assert _cli.main(argv) == 2
    _one_line(capsys, "already holds the results", "--force")
    assert (folder / result).read_text() == "an earlier run's"
    with pytest.raises(_Computed):  # --force: the earlier results are removed, it computes
        _cli.main([*argv, "--force"])
    assert not (folder / result).exists()


@pytest.mark.parametrize("command", COMMANDS)
@pytest.mark.parametrize("out", ["x" * 300, "/proc/rotorjax/out"], ids=["long name", "/proc"])
def test_an_out_that_cannot_be_created_is_exit_2_before_any_work(
    command, out, tmp_path, monkeypatch, capsys, no_compute
):
    monkeypatch.chdir(tmp_path)
    _orbit_file(tmp_path / "ORBIT")
    assert _cli.main([*COMMANDS[command], "--out", out]) == 2
    _one_line(capsys, "--out: cannot create or write", "nothing was computed")


def test_params_from_a_device_is_capped(tmp_path, capsys):
    assert _cli.main([*BASE, "--params", "/dev/zero", "--out", str(tmp_path / "out")]) == 2
    _one_line(capsys, "--params", "larger than")
    assert not (tmp_path / "out").exists()


def test_a_record_of_another_command_is_refused(tmp_path, capsys):
    path = tmp_path / "run.json"
    path.write_text(
        json.dumps(
            {
                "format": "rotorjax-run",
                "command": "sweep",
                "argv": [],
                "overrides": {},
                "arguments": {},
            }
        )
    )
    assert _cli.main(["simulate", "--params", str(path), "--out", str(tmp_path / "o")]) == 2
    _one_line(capsys, "records a sweep run, not simulate")
