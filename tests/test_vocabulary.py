"""One vocabulary, enforced: the canonical table of argument names.

`VOCABULARY` gives every argument name of the public API (`rotorjax.<name>`, its classes'
public methods, `rotorjax.plot.<name>`, `rotorjax.presets.<name>`) its meaning, its type
and its default. The tests walk every public signature and check each parameter against
it: the name is in the table, its annotation names the table's type, and its default is
the table's (or a listed exception, with its reason). A new argument is added here first,
with a name a reader of the table already knows.

Fields of the result types (`Response`, `Sweep`, `Fit`, ...) are data, not arguments:
their constructors are left out, their public methods (`check`, `value`, `interval`,
`to_xarray`, ...) are walked. Methods a base class outside rotorjax defines the interface
of (diffrax's solver, tuple's `index`) speak that library's vocabulary and are left out.
"""

import dataclasses
import inspect

import diffrax
import numpy as np
import pytest
from test_conventions import RETIRED, public_callables

import rotorjax as rj
import rotorjax.plot
from rotorjax import presets

REQUIRED = inspect.Parameter.empty  # no default: the caller must give it


class _Varies:
    def __repr__(self):
        return "VARIES"


VARIES = _Varies()  # the default differs per entry point; `why` says why


@dataclasses.dataclass(frozen=True)
class Arg:
    """One argument name: what it means, the type its annotation names (alternatives
    separated by " | "; None: any object, no annotation asked for), its default, and the
    entry points (by `__qualname__`) whose default differs, each with the reason."""

    meaning: str
    type: str | None
    default: object = REQUIRED
    why: str = ""
    others: dict = dataclasses.field(default_factory=dict)


PAPER_TOLERANCES = (
    "the paper's rtol 1e-9, atol 1e-13 m for simulations; tighter where the result is a "
    "map's fixed point (periodic_orbit, continuation: the map's accuracy bounds Newton's "
    "residual) or a synthetic record that must be cleaner than its noise (synthetic_*); "
    "identify's are its shooting windows' (its docstring)"
)

VOCABULARY = {
    # --- the model ---
    "params": Arg(
        "the rotor's `RotorParams` (simulate, periodic_orbit, continuation: or an `FERotor`)",
        "RotorParams",
    ),
    "m": Arg("rotor mass (kg)", "float"),
    "kxx": Arg("support stiffness along x (N/m)", "float"),
    "kyy": Arg("support stiffness along y (N/m)", "float"),
    "kxy": Arg("cross-coupled support stiffness (N/m)", "float"),
    "c": Arg("viscous damping (N s/m)", "float"),
    "e": Arg("imbalance eccentricity (m)", "float"),
    "delta": Arg(
        "the radial clearance (m)",
        "Float | float",
        VARIES,
        why="a field of RotorParams and an input of the contact laws (no default); figures "
        "and redraw take None: the result's own params.delta",
    ),
    "mu": Arg(
        "Coulomb friction coefficient",
        "float",
        others={
            "FERotor": (
                None,
                "the one-rub shorthand: None where elements= gives the rotor's elements",
            ),
            "FERotor.from_ross": (
                None,
                "the one-rub shorthand: None where elements= gives the rotor's elements",
            ),
        },
    ),
    "kc": Arg(
        "contact stiffness (N/m)",
        "float",
        others={
            "FERotor": (
                None,
                "the one-rub shorthand: None where elements= gives the rotor's elements",
            ),
            "FERotor.from_ross": (
                None,
                "the one-rub shorthand: None where elements= gives the rotor's elements",
            ),
        },
    ),
    "g": Arg(
        "gravitational acceleration (m/s^2)",
        "float",
        9.81,
        others={
            "FERotor": (
                0.0,
                "a rotor given by its matrices need not lie with y vertical (a vertical "
                "machine, a model whose static load is already in it): its gravity is opt-in",
            ),
            "FERotor.from_ross": (0.0, "the FERotor's own default, which it builds"),
        },
    ),
    # --- the finite-element rotor ---
    "M": Arg("an FE rotor's mass matrix (kg, kg m^2), DOFs (x, y, alpha, beta) a node", None),
    "K": Arg("an FE rotor's stiffness matrix (N/m, N m/rad)", None),
    "C": Arg("an FE rotor's damping matrix (N s/m; None: none)", None, None),
    "G": Arg("an FE rotor's gyroscopic matrix, times the speed (None: none)", None, None),
    "rub_node": Arg(
        "the node of an FE rotor whose x, y meet the stator",
        "int",
        others={
            "FERotor": (
                None,
                "the one-rub shorthand: None where elements= gives the rotor's elements",
            ),
            "FERotor.from_ross": (
                None,
                "the one-rub shorthand: None where elements= gives the rotor's elements",
            ),
        },
    ),
    "elements": Arg(
        "an FE rotor's force elements, a tuple of `Rub`s (None: the one-rub shorthand); with "
        "several, an element's parameter is named '<element name>.<field>', e.g. 'seal_1.kc'",
        "tuple",
        None,
    ),
    "element": Arg("the index of one of an FE rotor's `elements`", "int", 0),
    "relative": Arg(
        "a node's (u_x, u_x', u_y, u_y') as an element reads it (relative to a stator's centre)",
        None,
    ),
    "node_state": Arg("a node's (u_x, u_x', u_y, u_y') (m, primes d/dtau)", None),
    "own": Arg("an element's own states (a flexible stator's (u_sx, u_sx', u_sy, u_sy'))", None),
    "force": Arg("a force (f_x, f_y) (N) on a node", None),
    "stator": Arg("a rub's flexible `Stator` (None: a rigid stator)", None, None),
    "mass": Arg("a flexible stator's mass (kg)", None),
    "kx": Arg("a flexible stator's stiffness in x (N/m)", None),
    "ky": Arg("a flexible stator's stiffness in y (N/m)", None),
    "cx": Arg("a flexible stator's damping in x (N s/m)", None, 0.0),
    "cy": Arg("a flexible stator's damping in y (N s/m)", None, 0.0),
    "imbalance": Arg("an FE rotor's unbalance {node: (m_e (kg m), phase (rad))}", "dict", None),
    "states": Arg("states of a model, shape (..., state_size)", None),
    "probe_node": Arg(
        "the node of an FE rotor whose (u_x, u_x', u_y, u_y') the analyses read (None: the rub node)",
        "int | None",
        None,
    ),
    "caller": Arg("the entry point a refusal names, e.g. 'simulate'", "str"),
    # --- the journal bearing ---
    "diameter": Arg("a journal bearing's journal diameter D (m)", None),
    "length": Arg("a journal bearing's axial length L (m)", None),
    "clearance": Arg("an element's radial clearance (m): a journal bearing's c", None),
    "viscosity": Arg("a journal bearing's oil viscosity (Pa s)", None),
    "load": Arg("the static load (N, along -y) a journal bearing carries", None),
    "node": Arg(
        "a node of an FE rotor, in [0, nodes - 1]",
        "int",
        others={
            "identify": (None, "the node of the record; None: the rub node"),
            "FERotor.observed_at": (None, "None: the rub node"),
        },
    ),
    "rotor": Arg(
        "a rotor model: a `ross.Rotor` or a ROSS rotor file's path (from_ross), an `FERotor` "
        "(figures)",
        None,
    ),
    "basis": Arg(
        "a reduced FE rotor's basis (dofs x r), the one its M, K and modes give up to signs "
        "and rotations of repeated modes (with_basis: a file's)",
        None,
    ),
    "modes": Arg(
        "how many of the lowest modes: those a reduced FE rotor keeps, those an analysis "
        "reports (None: all, full order)",
        "int | None",
        None,
        others={
            "mode_shape_figure": (4, "one panel a mode: every mode of a large model is unreadable")
        },
    ),
    "probe_nodes": Arg(
        "nodes of an FE rotor whose x, y a reduced model keeps in its static correction",
        "tuple",
        (),
    ),
    "rotors": Arg(
        "FE rotors alike but for their values, one per member of a sweep of the speed "
        "(FERotor.stack)",
        None,
    ),
    "stator_offset": Arg(
        "an FE rotor's stator centre (o_x, o_y) at rest (m), the clearance circle's centre",
        None,
        (0.0, 0.0),
    ),
    "stator_mass": Arg(
        "an FE rotor's flexible stator's mass (kg; None: a rigid stator)", None, None
    ),
    "stator_kx": Arg("an FE rotor's flexible stator's stiffness in x (N/m)", None, None),
    "stator_ky": Arg("an FE rotor's flexible stator's stiffness in y (N/m)", None, None),
    "stator_cx": Arg("an FE rotor's flexible stator's damping in x (N s/m; None: 0)", None, None),
    "stator_cy": Arg("an FE rotor's flexible stator's damping in y (N s/m; None: 0)", None, None),
    "i": Arg("the parameter-set number of Table A1 / A2", "int"),
    "literal_kc": Arg(
        "take Table A1's kc as printed rather than as the figures need", "bool", False
    ),
    "overrides": Arg("RotorParams fields replacing the preset's", None),
    "contact": Arg(
        "the contact law (an `AbstractContact`)",
        "AbstractContact | AbstractHardLaw",
        rj.HardContact(),
        others={
            "Rub": (None, "None: the law the analysis is given (simulate's contact=)"),
            **{
                f"{owner}.{method}": (REQUIRED, "the analysis's law, which the vector field passes")
                for owner, methods in (
                    ("Rub", ("force", "law", "static_force", "switching")),
                    ("JournalBearing", ("force", "static_force")),
                    ("AbstractElement", ("law", "switching")),
                )
                for method in methods
            },
            "identify": (
                rj.SmoothContact(0.002),
                "multiple shooting differentiates the windows' end states: its gradients "
                "need a smooth law, and a width of 0.002 delta is close to the hard law",
            ),
            "multiple_shooting": (
                rj.SmoothContact(0.002),
                "identify's multiple-shooting residual, with identify's default law",
            ),
            "MultipleShooting.residual": (None, "None: the law the problem was made with"),
            "MultipleShooting.residual_and_jacobian": (
                None,
                "None: the law the problem was made with",
            ),
            "classify": (
                None,
                "None: the Response's own law (a Response carries the law it was simulated "
                "with), or HardContact() for RotorParams",
            ),
            "VectorField": (REQUIRED, "a vector field is built for one given law"),
            "DimensionalVectorField": (REQUIRED, "a vector field is built for one given law"),
            "FERotor.vector_field": (REQUIRED, "a vector field is built for one given law"),
        },
    ),
    "law": Arg("the hard law a `SmoothContact` smooths", "AbstractHardLaw", rj.HardContact()),
    "laws": Arg("contact laws to compare, name -> law", "Mapping", None),
    "friction": Arg("the friction law of a contact law", "AbstractFriction", rj.Coulomb()),
    "alpha": Arg("the Hunt-Crossley contact damping (s/m; None: undamped)", "float", None),
    "exponent": Arg("the Hertzian law's force exponent", "float", 1.5),
    "penetration": Arg(
        "the penetration r - delta (m) at which two contact laws' forces are matched", "float"
    ),
    "width": Arg(
        "the smoothing width of `SmoothContact`, relative to delta",
        "float",
        VARIES,
        why="SmoothContact's own default is a general smoothing of the hard law; "
        "compare_contact_laws ends its fits at identify's law, SmoothContact(0.002)",
    ),
    "radius": Arg("the journal radius R at the contact (m)", "float", 0.01),
    "imbalance_phase": Arg(
        "the imbalance force's direction at the keyphasor pulse (rad)",
        "Float | float",
        0.0,
        others={"AbstractModel.with_imbalance_phase": (REQUIRED, "the turn a model is given")},
    ),
    "fast_forcing": Arg(
        "evaluate the forcing's sin, cos with one shared range reduction", "bool", False
    ),
    # Contact-law and friction-law methods: the state at the rub.
    "ux": Arg("displacement along x (m); basins: the initial displacements", None),
    "uy": Arg("displacement along y (m); basins: the initial displacements", None),
    "vx": Arg(
        "velocity along x (m/s)",
        None,
        VARIES,
        why="optional (None) in `force`, required in the friction laws' direction",
    ),
    "vy": Arg(
        "velocity along y (m/s)",
        None,
        VARIES,
        why="optional (None) in `force`, required in the friction laws' direction",
    ),
    "r": Arg("the radial displacement |u| (m)", None),
    "gap": Arg("the radial displacement less the clearance, r - delta (m)", "Float"),
    "p": Arg("a penetration r - delta >= 0 (m) a force profile is evaluated at", "Float"),
    "reg": Arg("the friction regularisation", "AbstractRegularisation"),
    "x": Arg("a state (ux, ux', uy, uy') (m, primes d/dtau)", "Float"),
    # --- the speed ---
    "speed_ratio": Arg(
        "the shaft speed as n / omega_bar_n",
        None,
        VARIES,
        why="None where `speed` may be given instead (exactly one of the two); required "
        "where the ratio is the only input (RotorParams.speed, gravity_forcing)",
    ),
    "speed": Arg(
        "the shaft speed n (rad/s)",
        "Float | float",
        VARIES,
        why="None where `speed_ratio` may be given instead (an Orbit: from the keyphasor), "
        "or where FERotor.from_ross takes the bearings' only value; required where the "
        "speed is the only input (vector fields, friction laws, speed_in, modal analysis)",
    ),
    "speeds": Arg("shaft speeds n (rad/s), increasing (a Campbell diagram's axis)", None),
    "speed_ratios": Arg("the speed ratios a figure spans (None: a default range)", None, None),
    "omega_bar": Arg("the natural frequency omega_bar_n (rad/s) a speed is scaled by", None),
    "unit": Arg("a speed unit: 'ratio', 'rad/s' or 'rpm'", "str"),
    "speed_unit": Arg(
        "the speed axis' unit: 'ratio', 'rad/s' or 'rpm'",
        "str",
        VARIES,
        why="bifurcation_figure: None, the swept parameter itself (a sweep need not be of "
        "the speed); cascade_figure always spans speeds: 'ratio'",
    ),
    # --- integration ---
    "x0": Arg(
        "the initial state (ux, ux', uy, uy') (m, primes d/dtau) at tau = 0 (None: the "
        "static deflection, or a settled simulation's state for the shooting methods)",
        "Float",
        None,
    ),
    "revolutions": Arg(
        "a number of shaft revolutions: integrated (entry points) or drawn (figures)",
        "int",
        VARIES,
        why="each entry point's default is what its analysis needs settled (classify's "
        "1500: the paper's own run length); simulate and sweep ask for it; figures take "
        "None (all) or their own window",
    ),
    "keep": Arg(
        "the revolutions kept at the end of a run, one Poincaré point each",
        "int",
        VARIES,
        why="simulate and sweep ask for it; classify keeps enough for max_period's test "
        "(96), basins enough for its attractors (32), synthetic records what a fit reads",
    ),
    "transient": Arg("revolutions integrated and discarded before averaging", "int", 500),
    "samples_per_revolution": Arg(
        "waveform samples per kept revolution",
        "int",
        VARIES,
        why="simulate: 128 (orders up to 64 in a spectrum); synthetic_orbit: 64, a probe "
        "record's density; sweep: None, used only with spectra=True (32 then)",
    ),
    "solver": Arg("a diffrax adaptive solver (None: Tsit5)", "AbstractAdaptiveSolver", None),
    "rtol": Arg("the integrator's relative tolerance", "float", VARIES, why=PAPER_TOLERANCES),
    "atol": Arg("the integrator's absolute tolerance (m)", "float", VARIES, why=PAPER_TOLERANCES),
    "max_steps": Arg(
        "the integrator's step budget per revolution (None: 4000)",
        "int",
        None,
    ),
    "adjoint": Arg(
        "the diffrax adjoint for reverse-mode gradients",
        "AbstractAdjoint",
        diffrax.RecursiveCheckpointAdjoint(),
    ),
    "scan_kind": Arg(
        "the solver's stage loop: 'lax', 'checkpointed' or 'bounded'", "Literal", None
    ),
    "tolerance_revolutions": Arg(
        "revolutions of the exponent's tolerance check (0: none)",
        "int",
        100,
        others={"sweep": (0, "a member's check costs a second integration: off unless asked")},
    ),
    # --- analysis ---
    "response": Arg(
        "a `Response` (or a measured `Orbit` where the spectrum takes one)", "Response"
    ),
    "response_or_params": Arg("a `Response`, or `RotorParams` to simulate first", "Response"),
    "poincare": Arg("Poincaré points, shape (..., keep, 4) or (..., keep, 2) (m)", None),
    "period": Arg("k, the revolutions after which a periodic orbit repeats", "int", 1),
    "period_tol": Arg(
        "Poincaré points within period_tol * delta count as one return (decides the period)",
        "float",
        1e-3,
    ),
    "max_period": Arg("the longest period tried (None: keep // 2)", "int", None),
    "match_tol": Arg(
        "the set distance / delta at which two cells share an attractor", "float", 1e-2
    ),
    "exponent_revolutions": Arg("revolutions the exponent is averaged over", "int", 500),
    "exponent_tol": Arg("the exponent's resolution floor (per revolution)", "float", 0.01),
    "confidence": Arg("standard errors of the exponent's interval", "float", 3.0),
    "resolution": Arg("the widest exponent interval read as a zero exponent", "float", 0.05),
    "window": Arg("the spectrum's window: 'hann' or 'rectangular'", "Literal", "hann"),
    "ratio": Arg("the gravity-to-imbalance force ratio of the gravity criterion", "float", 0.1),
    "kind": Arg("a branch event's kind ('fold', 'period_doubling', ...)", "str"),
    # --- shooting and continuation ---
    "newton_tol": Arg(
        "Newton's tolerance on the residual / delta (shooting's max|P^k(x) - x|)",
        "float",
        1e-8,
        others={
            "harmonic_balance": (
                1e-10,
                "no integrator's error bounds the harmonic balance residual max|R| / delta: "
                "Newton reaches round-off",
            )
        },
    ),
    "harmonics": Arg(
        "H, the harmonics of tau / period a harmonic balance keeps",
        "int",
        10,
        others={
            "identify": (
                None,
                "the record's period k and the model's size set it: 32 harmonics of the "
                "shaft speed, H = 32 k, on a model solved by the low-rank split, 12 on a "
                "smaller one",
            )
        },
    ),
    "samples": Arg(
        "the AFT's samples a period (None: the power of two >= 4 (2 harmonics + 1))",
        "int",
        None,
    ),
    "tau": Arg("times in tau = n t (rad) a series is evaluated at", None),
    "max_newton_steps": Arg("Newton iterations at most", "int", 40),
    "settle": Arg("revolutions of the simulation behind the default x0", "int", 300),
    "name": Arg(
        "the name of a RotorParams field or control (the swept, continued or fitted one)",
        "str",
        others={
            "Rub": (None, "a rub's name, which prefixes its parameters; None: rub_<node>"),
            "JournalBearing": (
                None,
                "a bearing's name, which prefixes its parameters; None: bearing_<node>",
            ),
        },
    ),
    "start": Arg("the start of a range (continuation: the control's first value)", None),
    "stop": Arg("the end of a range (continuation: the control's last value)", None),
    "step": Arg("the arclength step (scaled unknowns)", "float", 0.02),
    "min_step": Arg("the smallest arclength step", "float", 1e-6),
    "max_step": Arg("the largest arclength step", "float", 0.1),
    "max_points": Arg("branch points at most", "int", 200),
    "max_corrector_steps": Arg("corrector iterations per point at most", "int", 12),
    "switch": Arg("levels of branch switching at period doublings", "int", 1),
    # --- batches ---
    "values": Arg(
        "the values of the swept parameter (None: `name` is a dict of them)",
        None,
        None,
        others={
            "FERotor.with_parameters": (REQUIRED, "the named parameters to set, name -> value"),
        },
    ),
    "value": Arg("the value to set a control or a named parameter to", None),
    "mode": Arg(
        "'independent' members, or 'follow' (each from the last's state)", "Literal", "independent"
    ),
    "chunk_size": Arg("members per compiled batch (None: all)", "int", None),
    "store": Arg("a folder to write and resume the run from (None: in memory)", None, None),
    "devices": Arg("the JAX devices to shard the members over (None: all)", None, None),
    "progress": Arg("show a progress bar (long runs: on)", "bool", True),
    "lyapunov": Arg("also estimate each member's largest Lyapunov exponent", "bool", False),
    "spectra": Arg("also keep each member's full spectrum", "bool", False),
    "balance": Arg("run members in the order of their cost (None: when it pays)", "bool", None),
    "velocity": Arg("the initial (ux', uy') of a basin map (m; primes d/dtau)", None, (0.0, 0.0)),
    "count": Arg("CPU devices to expose (None: all cores)", "int", None),
    # --- records and identification ---
    "orbit": Arg(
        "a measured `Orbit` (identify, multiple_shooting: or a sequence of them, one probe pair "
        "a node)",
        "Orbit",
    ),
    "guess": Arg(
        "`RotorParams` (identify: or an `FERotor`): the known values and the fitted ones' "
        "starting guess",
        "RotorParams",
    ),
    "fit": Arg(
        "the names of the RotorParams fields to fit (and nuisances)", "Sequence", ("kc", "mu")
    ),
    "method": Arg(
        "identify's method: 'auto', 'periodic' or 'shooting'",
        "str",
        "auto",
        others={
            "continuation": (
                "shooting",
                "a branch's orbits by 'shooting' (the map) or 'harmonic_balance'",
            ),
        },
    ),
    "search": Arg(
        "identify's global-search strategy: 'global', 'equation_error', 'guess'", "str", "global"
    ),
    "anneal": Arg(
        "smoothing widths (/ delta) of the stages before the last", "Sequence", (0.05, 0.01)
    ),
    "window_revolutions": Arg("revolutions per shooting window", "float", 0.5),
    "join_weight": Arg("weight of a window join's mismatch", "float", 10.0),
    "bounds": Arg("the global search's region, name -> (low, high)", "dict", None),
    "starts": Arg("Halton points of the global search", "int", 32),
    "polish": Arg("candidates polished", "int", 3),
    "probe_offset": Arg("the stator centre (x, y) in the probes' frame (m)", None, (0.0, 0.0)),
    "optimizer": Arg(
        "an optax transformation (None: Levenberg-Marquardt)", "GradientTransformation", None
    ),
    "max_iterations": Arg("optimiser steps per stage", "int", 100),
    "reseeds": Arg("restarts of stuck windows per stage", "int", 3),
    "ftol": Arg("the loss' relative decrease below which a fit has converged", "float", 1e-8),
    "identify_kwargs": Arg("keyword arguments handed to `identify`", None),
    "level": Arg("the confidence level of an interval", "float", 0.95),
    "noise": Arg("Gaussian noise's standard deviation, a fraction of delta", "float", 0.0),
    "seed": Arg("the random seed", "int", 0),
    "rate": Arg("the sampling rate (Hz)", "float", 20000.0),
    "probes": Arg("probe column name -> angle in degrees CCW from +x", None, None),
    "units": Arg(
        "the displacement columns' unit: 'm', 'mm', 'um' or 'mil'",
        "str",
        "m",
        others={
            "synthetic_probe_record": ("um", "it writes a record as a probe system does, in um")
        },
    ),
    "start_fraction": Arg(
        "the fraction of a revolution after a keyphasor pulse at which a record begins",
        "float",
        0.37,
    ),
    "pulse_samples": Arg("samples the keyphasor column is on at each pulse", "int", 3),
    "clock": Arg("the acquisition clock at the first sample (s)", "float", 12.5),
    "time": Arg("the name of the time column (s)", None, "t"),
    "keyphasor": Arg("the keyphasor column's name (None: t = 0 is a pulse)", None, None),
    "resample": Arg("resample a record to a whole number of samples a revolution", None, False),
    "data": Arg("a mapping of column name -> array", None),
    # --- outcomes (the result types' shared hooks, rotorjax._results) ---
    "outcome": Arg("an outcome, a member of the RESULTS enumeration", "RESULTS"),
    "codes": Arg("stored result codes, one per member (indices into `outcomes`)", None),
    "member": Arg("a batched result's member, by its flat (row-major) index", "int"),
    # --- files ---
    "path": Arg("a file path", None),
    "result": Arg("a result (`Response`, `Sweep`, `Fit`, ...)", None),
    "attrs": Arg("extra file attributes", "dict", None),
    "static": Arg("a model's static file entries, JSON values by name", "dict"),
    "arrays": Arg("a model's array file entries, by name", "dict"),
    "members": Arg(
        "the member axes of the result that holds a model in a file (None: none)", None, None
    ),
    # --- figures ---
    "ax": Arg("the matplotlib axes to draw on (None: a new figure)", None, None),
    "axes": Arg("the matplotlib axes (one per panel) to draw on (None: a new figure)", None, None),
    "sweep": Arg(
        "a `Sweep`", None, REQUIRED, others={"branches_figure": (None, "the branches alone")}
    ),
    "basins": Arg("a `Basins`", None),
    "branches": Arg("`Branch`es", None),
    "coordinate": Arg(
        "the coordinate drawn: 'ux', 'uy' or 'r'",
        "str",
        "ux",
        others={"response_figure": ("r", "a response's waveform panel draws r/delta, the rub")},
    ),
    "classification": Arg("the verdicts to colour by (None: computed)", None, None),
    "markersize": Arg("the marker size", "float", 1.0),
    "style": Arg("the cascade's style: 'waterfall' or 'map'", "str", "waterfall"),
    "frequency_unit": Arg("the frequency axis' unit: 'order' or 'hz'", "str", "order"),
    "max_order": Arg(
        "the highest order drawn",
        "float",
        VARIES,
        why="each figure's own axis: a cascade's orders up to 3, a single response's "
        "super-harmonics up to 5",
    ),
    "orders": Arg("the order lines drawn on a cascade", None, (-1.0, -0.5, 0.5, 1.0, 2.0)),
    "decades": Arg("decades of amplitude a cascade's colour spans", "float", 4.0),
    "full": Arg("draw the full (forward/backward) spectrum", "bool", False),
}

# A name that means something else at one entry point. Each is a candidate for a rename
# in a later release (CHANGELOG); until then the exception and its reason are written here.
OVERLOADED = {
    ("orbit_figure", "contact"): Arg(
        "draw the contact arcs and the rubbing stretches", "bool", True, why="a drawing switch"
    ),
    ("orbit_figure", "keyphasor"): Arg(
        "draw the keyphasor dots", "bool", True, why="a drawing switch"
    ),
    ("fit_figure", "fit"): Arg("the `Fit` to draw", None, why="the figure's one input"),
    ("fit_figure", "revolutions"): Arg(
        "the last revolutions drawn (None: all)",
        "float",
        None,
        why="a window of a record, which need not be whole revolutions",
    ),
    ("by_name", "name"): Arg("a preset's name, e.g. 'PS1'", "str", why="a preset, not a field"),
    ("response_figure", "clearance"): Arg(
        "the clearance drawn (m; None: the response's delta)",
        "float",
        None,
        why="the same quantity orbit_figure and redraw call `delta`",
    ),
}

RESULT_TYPES = (
    rj.Basins,
    rj.BearingCoefficients,
    rj.Branch,
    rj.BranchEvent,
    rj.ContactLawComparison,
    rj.Fit,
    rj.FullSpectrum,
    rj.HarmonicOrbit,
    rj.MultipleShooting,
    rj.LyapunovExponent,
    rj.LyapunovSpectrum,
    rj.Orbit,
    rj.PeriodicOrbit,
    rj.Response,
    rj.Spectrum,
    rj.Sweep,
    presets.PaperCase,
)


def _ours(obj) -> bool:
    return getattr(obj, "__module__", "").startswith("rotorjax")


def _foreign_interface(cls, name: str) -> bool:
    """Whether a base class outside rotorjax (diffrax's solver, tuple) defines `name`."""
    return any(name in vars(base) for base in cls.__mro__[1:] if not _ours(base))


MODULES = {"rotorjax.presets": presets, "rotorjax.plot": rotorjax.plot, "rotorjax": rj}


def _owner(qualname: str):
    """The class a walked method belongs to (None for a function or a class)."""
    for prefix, module in MODULES.items():
        if qualname.startswith(prefix + "."):
            parts = qualname[len(prefix) + 1 :].split(".")
            return getattr(module, parts[0]) if len(parts) == 2 else None
    raise AssertionError(qualname)


def _entry_points():
    """(qualname, callable) for every public callable rotorjax defines, each once."""
    # The objects are kept (not only their ids): a bound classmethod is made anew by each
    # attribute access, and a freed one's id can be reused by the next, skipping it.
    seen = {}
    for qualname, obj in public_callables():
        owner = _owner(qualname)
        if not _ours(obj) or id(obj) in seen:
            continue
        if obj in RESULT_TYPES:  # its fields are data, not arguments
            continue
        if owner is not None and _foreign_interface(owner, qualname.rsplit(".", 1)[1]):
            continue
        seen[id(obj)] = obj
        yield qualname, obj


def _row(obj, name: str) -> Arg | None:
    return OVERLOADED.get((obj.__qualname__, name), VOCABULARY.get(name))


def _annotation(parameter) -> str | None:
    """The annotation as text, or None where there is none (or `Any`)."""
    if parameter.annotation is inspect.Parameter.empty:
        return None
    text = inspect.formatannotation(parameter.annotation)
    return None if text in ("Any", "typing.Any") else text


def _problems(obj, parameter) -> list[str]:
    name = parameter.name
    row = _row(obj, name)
    if row is None:
        return ["not in VOCABULARY"]
    problems = []
    text = _annotation(parameter)
    if row.type is not None and text is not None:
        if not any(t in text for t in row.type.split(" | ")):
            problems.append(f"annotation {text} names none of {row.type}")
    owner = obj.__qualname__.split(".")[0] if inspect.isclass(obj) else obj.__qualname__
    expected, _ = row.others.get(owner, (row.default, ""))
    if expected is not VARIES and repr(parameter.default) != repr(expected):
        shown = "none (required)" if expected is REQUIRED else repr(expected)
        problems.append(f"default {parameter.default!r}, table {shown}")
    return problems


def _signatures():
    for qualname, obj in _entry_points():
        parameters = inspect.signature(obj).parameters.values()
        yield qualname, obj, [p for p in parameters if p.name not in ("self", "cls")]


def test_every_public_argument_is_in_the_table():
    checked, offending = 0, []
    for qualname, obj, parameters in _signatures():
        for parameter in parameters:
            checked += 1
            offending += [f"{qualname}({parameter.name}): {p}" for p in _problems(obj, parameter)]
    assert checked > 300  # the walk reached the package's signatures
    assert offending == []


def test_the_table_is_well_formed():
    """Each row has a meaning; an entry point's own default and a default that varies
    carry their reason; every row and exception names an argument that exists."""
    used = {p.name for _, _, ps in _signatures() for p in ps}
    for name, row in {**VOCABULARY, **{k[1]: v for k, v in OVERLOADED.items()}}.items():
        assert row.meaning, name
        assert row.default is not VARIES or row.why, f"{name}: a varying default needs why"
        assert all(why for _, why in row.others.values()), f"{name}: others need reasons"
        assert name in used, f"{name}: no public signature has it"
    for (where, name), row in OVERLOADED.items():
        assert row.why, (where, name)
    assert not RETIRED & set(VOCABULARY)


def test_retired_names_stay_out():
    found = [
        f"{qualname}({p.name})"
        for qualname, _, ps in _signatures()
        for p in ps
        if p.name in RETIRED
    ]
    assert found == []


P = presets.symmetric(1, c=4820.0)
CONTINUATION = (P, "c", 4000.0, 4100.0)
# A two-member sweep's data, built directly (nothing integrated).
SWEEP = rj.Sweep(
    name="c",
    values=np.array([4000.0, 4100.0]),
    params=P,
    speed=np.ones(2),
    direction=np.zeros(2, int),
    poincare=np.zeros((2, 4, 4)),
    final_state=np.zeros((2, 4)),
    success=np.ones(2, bool),
    result=np.zeros(2, int),
    num_steps=np.zeros(2, int),
    num_rejected=np.zeros(2, int),
    revolutions=8,
    mode="independent",
)
# Each keyword renamed before the first release, passed under its old name (the last
# keyword): Python's own `TypeError`, as no release ever had the old names.
OLD_NAME_CALLS = [
    (rj.periodic_orbit, (P, 1.54), {"guess": [0.0, 0.0]}),
    (rj.periodic_orbit, (P, 1.54), {"tol": 2.0}),
    (rj.continuation, CONTINUATION, {"speed_ratio": 1.54, "tol": 2.0}),
    (rj.continuation, CONTINUATION, {"speed_ratio": 1.54, "guess": [0.0]}),
    (rj.poincare_period, (np.zeros((4, 4)), 1e-4), {"tol": 0.0}),
    (rj.classify, (P, 1.54), {"tol": 2.0}),
    (rj.classify_sweep, (SWEEP,), {"tol": 2.0}),
    (rj.basins, (P, 1.54), {"ux": [0.0], "uy": [0.0], "tol": 2.0}),
    (rj.synthetic_probe_record, (P, 1.54), {"start": 2.0}),
    (rj.synthetic_probe_record, (P, 1.54), {"offset": (0.0, 0.0)}),
]


@pytest.mark.parametrize(
    "function, args, kwargs",
    OLD_NAME_CALLS,
    ids=[f"{f.__name__}-{list(k)[-1]}" for f, _, k in OLD_NAME_CALLS],
)
def test_an_old_name_is_an_unexpected_keyword(function, args, kwargs):
    with pytest.raises(TypeError, match=f"unexpected keyword argument '{list(kwargs)[-1]}'"):
        function(*args, **kwargs)


def test_period_tol_is_the_tolerance_that_finds_the_period():
    # Period-2 points: tolerances either side of their 0.5 delta spacing.
    points = np.tile([[0.0, 0, 0, 0], [5e-5, 0, 0, 0]], (4, 1))
    assert rj.poincare_period(points, 1e-4, period_tol=0.1) == 2
    assert rj.poincare_period(points, 1e-4, period_tol=0.9) == 1


def test_keep_of_a_probe_record_is_a_whole_number_of_revolutions():
    with pytest.raises(ValueError, match="keep"):
        rj.synthetic_probe_record(P, 1.54, revolutions=12, keep=2.5)
    with pytest.raises(TypeError, match="keep"):
        rj.synthetic_probe_record(P, 1.54, revolutions=12, keep="2")
    with pytest.raises(ValueError, match="keep"):
        rj.synthetic_probe_record(P, 1.54, revolutions=12, keep=12)


def test_a_whole_float_keep_of_a_probe_record_is_refused():
    with pytest.raises(TypeError, match="keep must be an integer"):
        rj.synthetic_probe_record(P, 1.54, revolutions=3, keep=2.0, rate=2000.0)
