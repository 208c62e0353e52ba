"""`rotorjax identify --compare LAWS`: fit each named contact law to the record, rank them
by BIC and write RUN/compare.json."""

import json
import sys
from pathlib import Path

from ._args import UserError
from ._runs import Run, checked, finite, write_records

# The laws `rotorjax identify --compare` knows by name: (class, keyword arguments).
COMPARE_LAWS = {
    "linear": ("HardContact", {}),
    "hertz": ("HertzContact", {"exponent": 1.5}),
}


def compare_laws(text: str) -> dict:
    """The laws of ``--compare linear,hertz``, by name: two or more distinct ones."""
    import rotorjax

    names = [s.strip() for s in text.split(",") if s.strip()]
    unknown = [n for n in names if n not in COMPARE_LAWS]
    if len(names) < 2 or unknown or len(set(names)) != len(names):
        raise UserError(
            f"--compare takes two or more distinct laws of {', '.join(COMPARE_LAWS)}, got {text!r}"
        )
    return {n: getattr(rotorjax, COMPARE_LAWS[n][0])(**COMPARE_LAWS[n][1]) for n in names}


def compare(run: Run, path: Path, orbit, fit: tuple[str, ...]) -> int:
    """Fit each named law to the `orbit` read from `path`, print the table, write
    RUN/compare.json and the run records; exit 1 when no law fitted. `run.params` is the
    known rotor and the guess (a preset's, or an FE rotor's, whose record was taken at
    `--node`)."""
    from .. import compare_contact_laws

    args = run.args
    laws = compare_laws(args.compare)
    comparison = checked(
        compare_contact_laws,
        orbit,
        run.params,
        laws=laws,
        fit=fit,
        method=args.method,
        window_revolutions=args.window_revolutions,
        max_steps=args.max_steps,
        node=args.node,
    )
    print(comparison)
    run.folder.mkdir(parents=True, exist_ok=True)
    record = write_records(
        run,
        orbit=str(path),
        speed=float(orbit.speed),
        fit=list(fit),
        window_revolutions=args.window_revolutions,
        max_steps=args.max_steps,
        compare=list(laws),
        method=args.method,
        node=args.node,
    )
    table = comparison.to_dict()
    for row in table["laws"].values():
        for key in ("rms", "misfit_ratio", "misfit_threshold", "log_likelihood", "aic", "bic"):
            row[key] = finite(row[key])
        for group in ("values", "stderr"):
            row[group] = {n: finite(v) for n, v in row[group].items()}
    values = run.folder / "compare.json"
    values.write_text(json.dumps(table, indent=2, allow_nan=False) + "\n", encoding="utf-8")
    for written in (record, values):
        print(f"  wrote {written}")
    if not comparison.success:
        print(
            f"rotorjax identify: error: no law fitted the record: {comparison.reason}",
            file=sys.stderr,
        )
        return 1
    return 0
