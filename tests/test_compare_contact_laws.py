"""compare_contact_laws (issue 12): on records generated with each law (hard form, 1 %
probe noise: the linear, the Hertzian and the damped linear law) it ranks the generating
law first and recovers its kc within 3 % and mu within 5 % (and the damping alpha); the
table prints and converts to a dict; identify fits a law's own parameter."""

import dataclasses
import math

import numpy as np
import pytest

import rotorjax as rj
from rotorjax import presets

PARAMS = presets.symmetric(1, c=4820.0)  # Fig. 4: period 2 at n = 1.54 omega_bar
DELTA = float(PARAMS.delta)
# The Hertzian law matched to the linear one at a penetration of 0.1 delta.
KC = {"linear": float(PARAMS.kc), "hertz": float(PARAMS.kc) * (0.1 * DELTA) ** -0.5}
LAWS = {"linear": rj.HardContact(), "hertz": rj.HertzContact(exponent=1.5)}


class _PerLaw(dict):
    """law name -> value, each made by `make(name)` the first time a test reads it: a test
    (or an xdist worker that took only some of this module's tests) pays for the laws it
    reads, not for every law's record and comparison."""

    def __init__(self, make):
        super().__init__()
        self._make = make

    def __missing__(self, name):
        if name not in LAWS:
            raise KeyError(name)
        self[name] = value = self._make(name)
        return value


@pytest.fixture(scope="module")
def records():
    def record(name):
        truth = dataclasses.replace(PARAMS, kc=PARAMS.kc * 0 + KC[name])
        return rj.synthetic_orbit(
            truth,
            1.54,
            revolutions=210,
            keep=10,
            samples_per_revolution=64,
            noise=0.01,
            seed=3,
            contact=LAWS[name],
        )

    return _PerLaw(record)


@pytest.fixture(scope="module")
def comparisons(records):
    # The guess: the linear law's kc off by a factor 2 (only a fallback start) and mu = 0.1.
    guess = dataclasses.replace(PARAMS, kc=2 * PARAMS.kc, mu=PARAMS.mu * 0 + 0.1)
    return _PerLaw(lambda name: rj.compare_contact_laws(records[name], guess, laws=LAWS))


@pytest.mark.slow
@pytest.mark.parametrize("generating", list(LAWS))
def test_ranks_the_generating_law_first_and_recovers_it(comparisons, generating):
    comparison = comparisons[generating]
    print(f"record generated with {generating}:\n{comparison}")
    assert comparison.best == generating, str(comparison)
    fit = comparison.fits[generating]
    assert bool(fit.success), fit.reason
    assert fit.value("kc") == pytest.approx(KC[generating], rel=0.03), str(comparison)
    assert fit.value("mu") == pytest.approx(float(PARAMS.mu), rel=0.05), str(comparison)
    # The misfit is the noise (1 % of delta), and the other law's is larger.
    assert 0.009 < fit.rms < 0.011
    other = next(name for name in LAWS if name != generating)
    assert comparison.fits[other].rms > fit.rms


@pytest.mark.slow
def test_table_and_information_criteria(comparisons, records):
    comparison = comparisons["hertz"]
    table = comparison.to_dict()
    assert table["best"] == "hertz" and table["ranking"][0] == "hertz"
    assert set(table["laws"]) == set(LAWS)
    for name, row in table["laws"].items():
        fit = comparison.fits[name]
        assert set(row["values"]) == {"kc", "mu"} and set(row["stderr"]) == {"kc", "mu"}
        # Gaussian log-likelihood at sigma^2 = RSS / N; k = 2 + 1 for a steady-state fit,
        # 2 + 4 windows + 1 for multiple shooting (the window states are free).
        n = fit.measured.size
        sigma2 = (fit.rms * DELTA) ** 2
        assert row["log_likelihood"] == pytest.approx(
            -0.5 * n * (math.log(2 * math.pi * sigma2) + 1)
        )
        windows = fit.window_states.shape[0] if fit.method == "shooting" else 0
        k = 2 + 4 * windows + 1
        assert row["aic"] == pytest.approx(2 * k - 2 * row["log_likelihood"])
        assert row["bic"] == pytest.approx(k * math.log(n) - 2 * row["log_likelihood"])
    text = str(comparison)
    assert "best: hertz" in text and "linear" in text


@pytest.mark.slow
def test_identify_fits_a_law_parameter(records):
    """contact.exponent fitted with mu on the Hertzian record (exponent 1.5), kc known in
    its units. (Fitted together with kc, the exponent is not determined by one record:
    kc g^e over the narrow range of penetrations trades kc against e; measured relative
    standard error of kc 0.96.)"""
    truth = dataclasses.replace(PARAMS, kc=PARAMS.kc * 0 + KC["hertz"])
    guess = dataclasses.replace(truth, mu=PARAMS.mu * 0 + 0.2)
    fit = rj.identify(
        records["hertz"],
        guess,
        ("mu", "contact.exponent"),
        contact=rj.SmoothContact(0.002, rj.HertzContact(exponent=1.45)),
    )
    assert bool(fit.success), fit.reason
    err = float(fit.stderr["contact.exponent"])
    assert fit.value("contact.exponent") == pytest.approx(1.5, abs=max(3 * err, 1e-3))
    assert err < 0.01
    assert fit.value("mu") == pytest.approx(float(PARAMS.mu), rel=0.05)
    assert fit.contact.law.exponent == pytest.approx(fit.value("contact.exponent"))


@pytest.mark.slow
def test_fits_and_ranks_a_damped_law():
    """A record generated with the Hunt-Crossley damped linear law (alpha = 2 s/m, hard
    form, 1 % noise): compared with the undamped law, the damped one ranks first, and its
    fit recovers alpha (fitted from the law's 0.5 through `contact.alpha`) with kc and mu.
    Measured: alpha 1.998 +/- 0.044, kc -0.4 %, mu -0.1 %; the undamped law's misfit 0.0155
    delta against the noise's 0.01, its BIC 1.1e3 higher."""
    alpha = 2.0
    orbit = rj.synthetic_orbit(
        PARAMS,
        1.54,
        revolutions=210,
        keep=10,
        samples_per_revolution=64,
        noise=0.01,
        seed=3,
        contact=rj.HardContact(alpha=alpha),
    )
    guess = dataclasses.replace(PARAMS, mu=PARAMS.mu * 0 + 0.1)
    laws = {"linear": rj.HardContact(), "linear-damped": rj.HardContact(alpha=0.5)}
    comparison = rj.compare_contact_laws(orbit, guess, laws=laws, fit=("kc", "mu", "contact.alpha"))
    print(comparison)
    assert comparison.best == "linear-damped", str(comparison)
    fit = comparison.fits["linear-damped"]
    assert bool(fit.success), fit.reason
    err = float(fit.stderr["contact.alpha"])
    assert err < 0.05 * alpha
    assert fit.value("contact.alpha") == pytest.approx(alpha, abs=3 * err)
    assert fit.value("kc") == pytest.approx(float(PARAMS.kc), rel=0.03)
    assert fit.value("mu") == pytest.approx(float(PARAMS.mu), rel=0.05)
    assert 0.009 < fit.rms < 0.011
    # The undamped law has no alpha to fit, and cannot reach the noise level.
    assert "contact.alpha" not in comparison.fits["linear"].stderr
    assert comparison.fits["linear"].rms > 1.2 * fit.rms


def _circular_record():
    """Four revolutions of a circular orbit at 1.2 delta, 64 samples a revolution: a
    record for the refusals, which come before any fit (nothing is simulated)."""
    speed = float(PARAMS.speed(1.54))
    t = np.arange(4 * 64) * (2 * np.pi / 64) / speed
    radius = 1.2 * DELTA
    return rj.Orbit(t, radius * np.cos(speed * t), radius * np.sin(speed * t), speed)


def test_bad_arguments():
    orbit = _circular_record()
    with pytest.raises(TypeError, match="laws"):
        rj.compare_contact_laws(orbit, PARAMS, laws={"smooth": rj.SmoothContact()})
    # A law parameter is fitted from its value in the law: an undamped law has no alpha.
    with pytest.raises(ValueError, match="contact.alpha"):
        rj.identify(orbit, PARAMS, ("kc", "contact.alpha"), contact=rj.HardContact())
    with pytest.raises(TypeError, match="hard law"):
        rj.synthetic_orbit(PARAMS, 1.54, contact=rj.SmoothContact())


def test_a_guess_that_is_no_model_is_refused_naming_it():
    """The guess becomes a model at compare_contact_laws' top: anything else is refused
    before any fit, naming the argument."""
    with pytest.raises(TypeError, match="compare_contact_laws: guess must be RotorParams or an"):
        rj.compare_contact_laws(_circular_record(), {"kc": 1e6})


# A short, cheap record where the two laws are told apart in the default suite: at c = 6000
# the rotor settles within 60 revolutions on a rubbing period-1 orbit whose penetration
# varies along the arc of contact, so kc g and kc g^1.5 give different orbits; at 0.3 %
# noise the generating law's BIC is lower by about 60.
SMALL = presets.symmetric(1, c=6000.0)
SMALL_KC = {"linear": float(SMALL.kc), "hertz": float(SMALL.kc) * (0.1 * DELTA) ** -0.5}


@pytest.fixture(scope="module")
def small_comparisons():
    guess = dataclasses.replace(SMALL, kc=2 * SMALL.kc, mu=SMALL.mu * 0 + 0.1)
    out = {}
    for name, law in LAWS.items():
        truth = dataclasses.replace(SMALL, kc=SMALL.kc * 0 + SMALL_KC[name])
        orbit = rj.synthetic_orbit(
            truth,
            1.54,
            revolutions=60,
            keep=3,
            samples_per_revolution=32,
            noise=0.003,
            seed=3,
            contact=law,
        )
        out[name] = rj.compare_contact_laws(
            orbit, guess, laws=LAWS, method="periodic", starts=8, polish=1
        )
    return out


@pytest.mark.parametrize("generating", list(LAWS))
def test_a_short_record_ranks_the_generating_law_first(small_comparisons, generating):
    """The fast sibling of `test_ranks_the_generating_law_first_and_recovers_it`: on a
    3-revolution record of each law, the comparison ranks that law first by more than 10 in
    BIC (strong evidence; measured 56 and 63), and its fit holds kc within 3 standard
    errors of the truth and mu within 5 %."""
    comparison = small_comparisons[generating]
    other = next(name for name in LAWS if name != generating)
    assert comparison.ranking == [generating, other], str(comparison)
    assert comparison.best == generating, str(comparison)
    fits = comparison.fits
    assert fits[other].bic - fits[generating].bic > 10.0, str(comparison)
    fit = fits[generating]
    assert abs(fit.value("kc") - SMALL_KC[generating]) < 3 * float(fit.stderr["kc"])
    assert fit.value("mu") == pytest.approx(float(SMALL.mu), rel=0.05)
