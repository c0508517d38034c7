"""forward-dynamics-simulation, periodic-motion-torques and adjugate-inverse solve without sympy or scipy.

The two chapter 11 exercises evaluate the shipped numeric form of the equations of motion
(`derived_models.numeric`) and integrate with numpy's own Dormand-Prince (`solutions.ode`);
these tests check that nothing imports sympy or scipy on their `solve` and `new-exercise`
paths, and that their answers are those of the symbolic equations integrated by scipy, to
far less than the grading tolerance of each answer.
"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from robocourse.exercises import derived_models
from robocourse.exercises import lagrange as exercises
from robocourse.exercises.lagrange import FORWARD_DYNAMICS, PERIODIC_TORQUES
from robocourse.solutions import lagrange as lg
from robocourse.solutions import ode, simulate

PROBE = """
import json, sys
from robocourse.cli.main import main
for args in json.loads(sys.argv[1]):
    sys.argv = ["robocourse", *args]
    try:
        main()
    except SystemExit as exc:
        assert not exc.code, (args, exc.code)
heavy = sorted({"sympy", "scipy"} & {m.split(".")[0] for m in sys.modules})
sys.stderr.write("\\nHEAVY " + json.dumps(heavy))
"""


def test_solve_and_new_exercise_import_neither_sympy_nor_scipy(tmp_path):
    commands = []
    for exercise, refs in [
        ("forward-dynamics-simulation", ["figure-11.2", "example-11.3"]),
        ("periodic-motion-torques", ["example-11.4"]),
        ("adjugate-inverse", ["example-A.1"]),
    ]:
        for seed in (0, 7, 12):
            commands.append(["solve", exercise, "--seed", str(seed)])
            commands.append(["new-exercise", exercise, "--seed", str(seed), "-o", str(tmp_path / f"{exercise}.ipynb")])
        for ref in refs:
            commands.append(["solve", ref])
            commands.append(["solve", ref, "--json"])
            commands.append(["new-exercise", ref, "-o", str(tmp_path / f"{ref}.ipynb")])
    run = subprocess.run(
        [sys.executable, "-c", PROBE, json.dumps(commands)], capture_output=True, text=True, timeout=300
    )
    assert run.returncode == 0, run.stderr[-2000:]
    assert json.loads(run.stderr.rsplit("HEAVY ", 1)[1]) == []
    assert run.stdout.count("q_deg") >= 7 and run.stdout.count("tau") >= 5
    assert len(list(tmp_path.glob("*.ipynb"))) == 3 + 4  # one per exercise, one per textbook variant


# --- the integrator ---------------------------------------------------------------------


def test_dormand_prince_meets_its_tolerance_on_an_oscillator_at_any_time():
    t = np.linspace(0.0, 20.0, 333)  # samples between the steps: the continuous extension
    x = ode.dormand_prince(lambda t, x: np.array([x[1], -x[0]]), [1.0, 0.0], t, rtol=1e-10, atol=1e-10)
    assert np.abs(x[:, 0] - np.cos(t)).max() < 1e-8 and np.abs(x[:, 1] + np.sin(t)).max() < 1e-8


def test_dormand_prince_is_scipys_rk45_scheme():
    rng = np.random.default_rng(4)
    A = rng.normal(size=(3, 3))

    def f(t, x):
        return A @ x + np.sin(t) * x[::-1]

    t = np.linspace(0.5, 3.0, 26)
    ours = ode.dormand_prince(f, [1.0, -0.5, 0.25], t, t0=0.5, rtol=1e-8, atol=1e-10)
    theirs = solve_ivp(f, (0.5, 3.0), [1.0, -0.5, 0.25], method="RK45", t_eval=t, rtol=1e-8, atol=1e-10).y.T
    # the same tableau, controller and first step: the same steps, up to rounding
    assert np.abs(ours - theirs).max() < 1e-12
    assert np.array_equal(ours[0], [1.0, -0.5, 0.25])


def test_dormand_prince_errors():
    with pytest.raises(ValueError, match="t_eval must increase strictly"):
        ode.dormand_prince(lambda t, x: x, [1.0], [0.0, 2.0, 1.0])
    with pytest.raises(ValueError, match="rtol > 0"):
        ode.dormand_prince(lambda t, x: x, [1.0], [0.0, 1.0], rtol=0.0)
    # x' = x², x(0) = 1 leaves every bound at t = 1
    with np.errstate(over="ignore", invalid="ignore"), pytest.raises(ode.IntegrationError, match="stopped at t = 1"):
        ode.dormand_prince(lambda t, x: x**2, [1.0], [0.0, 2.0])
    assert ode.dormand_prince(lambda t, x: -x, [2.0], []).shape == (0, 1)


# --- forward-dynamics-simulation ----------------------------------------------------------


def _scipy(p, damping=True, method="DOP853", tol=1e-9, symbolic=True):
    """The answer by scipy's solve_ivp: as it was computed before, from the symbolic equations lambdified,
    or (quicker, for references at tighter tolerances) from their compiled numeric form."""
    data = dict(p["data"])
    if not damping:
        data.update({k: 0.0 for k in data if k.startswith("c")})
    if symbolic:
        f = lg.state_space_function(derived_models.equations_of_motion(p["system"]), data)
    else:
        f = derived_models.numeric_equations_of_motion(p["system"]).state_space_function(data)
    n = len(p["q0_deg"])
    times = np.asarray(p["times"], float)
    x0 = np.concatenate([np.radians(p["q0_deg"]), np.zeros(n)])
    run = solve_ivp(f, (0.0, times[-1]), x0, method=method, t_eval=times, rtol=tol, atol=tol)
    assert run.status == 0
    return np.degrees(run.y.T[:, :n])


def _fd_variants(seeds):
    return [FORWARD_DYNAMICS.variant(ref=ref) for ref in FORWARD_DYNAMICS.textbook] + [
        FORWARD_DYNAMICS.variant(seed) for seed in seeds
    ]


def _agree_with_scipy(seeds, damping):
    (spec,) = FORWARD_DYNAMICS.variant(0).answers()
    tolerance = spec.options["atol"]  # 0.5 degrees
    assert tolerance == 0.5 and spec.options["rtol"] == 0.0
    for v in _fd_variants(seeds):
        ours = exercises._simulate(exercises._key(v.params), damping)
        # the same method in scipy: equal to rounding
        assert np.abs(ours - _scipy(v.params, damping, "RK45", symbolic=False)).max() < 1e-6
        # scipy's 8th-order method on the symbolic equations, as the exercise used it, and at a tolerance
        # 1000 times tighter
        difference = max(
            np.abs(ours - _scipy(v.params, damping)).max(),
            np.abs(ours - _scipy(v.params, damping, tol=1e-12, symbolic=False)).max(),
        )
        # the undamped arm of Example 11.3 swings chaotically for 10 s: there the old answer was as far out
        bound = 0.02 if (not damping and v.ref == "example-11.3") else 2e-3
        assert difference < bound <= tolerance / 25, (v.params, difference)


@pytest.mark.parametrize("damping", [True, False])
def test_simulation_answers_agree_with_scipy_far_within_the_grading_tolerance(damping):
    _agree_with_scipy(range(5), damping)


@pytest.mark.slow
@pytest.mark.parametrize("damping", [True, False])
def test_simulation_answers_agree_with_scipy_over_many_seeds(damping):
    _agree_with_scipy(range(5, 45), damping)


def test_simulation_reference_grades_full_marks_and_names_the_mistake():
    for v in _fd_variants(range(3)):
        (spec,) = v.answers()
        assert spec.compare(_scipy(v.params).tolist()).fraction == 1.0
        assert spec.compare(_scipy(v.params, damping=False).tolist()).mistake == "no-damping"


def test_simulate_eom_numeric_form_agrees_with_the_symbolic_one():
    # the same equations, compiled or lambdified, give the same motion through the same integrator
    for system, data, q0 in [("single-link", lg.EXAMPLE_11_1, [0.2]), ("two-link", lg.TABLE_11_1, [0.3, -0.5])]:
        t = np.linspace(0.0, 2.0, 41)
        symbolic = simulate.simulate_eom(
            derived_models.equations_of_motion(system), data, q0, [0.0] * len(q0), 2.0, t_eval=t
        )
        numeric = simulate.simulate_eom(
            derived_models.numeric_equations_of_motion(system), data, q0, [0.0] * len(q0), 2.0, t_eval=t
        )
        assert np.abs(symbolic.x - numeric.x).max() < 1e-10
        assert np.abs(symbolic.energy - numeric.energy).max() < 1e-9
        own = simulate.simulate_eom(
            derived_models.numeric_equations_of_motion(system),
            data,
            q0,
            [0.0] * len(q0),
            2.0,
            t_eval=t,
            method=simulate.OWN_METHOD,
        )
        assert np.abs(symbolic.x - own.x).max() < 1e-8


def test_numeric_simulation_names_a_singular_state():
    eom = derived_models.numeric_equations_of_motion("height")
    data = {k: lg.EXAMPLE_11_1[k] for k in ("m1", "a1", "I1", "g")}
    # falling from y1 = 0.45 m to y1 = -a1 = -0.5 m, where the terms divide by zero
    message = r"at t = 0\.66\d* s: the equations of motion are undefined \(division by zero\) at q = \[-0\.5\]"
    with pytest.raises(lg.SingularMassMatrixError, match=message):
        simulate.simulate_eom(eom, data, [0.45], [0.0], 2.0, method=simulate.OWN_METHOD)
    with pytest.raises(lg.SingularMassMatrixError, match=message):  # as the symbolic equations say
        simulate.simulate_eom(
            derived_models.equations_of_motion("height"), data, [0.45], [0.0], 2.0, method=simulate.OWN_METHOD
        )


# --- periodic-motion-torques ----------------------------------------------------------------


def test_periodic_torques_are_the_symbolic_ones():
    variants = [PERIODIC_TORQUES.variant(ref="example-11.4")] + [PERIODIC_TORQUES.variant(s) for s in range(40)]
    symbolic = derived_models.equations_of_motion("two-link")
    for v in variants:
        p = v.params
        omega = 2 * np.pi / p["period"]
        for friction in (True, False):
            _, expected = simulate.example_11_4(np.asarray(p["times"]), omega=omega, friction=friction, eom=symbolic)
            ours = exercises._periodic(exercises._key(p), friction_override=friction)
            assert np.abs(ours - expected).max() < 1e-10
        gravity_free = lg.numeric_terms(symbolic, {**lg.TABLE_11_1, "g": 0.0})
        q, qd, qdd = simulate.example_11_4_motion(np.asarray(p["times"]), omega)
        c = np.array(simulate.TABLE_11_1_DAMPING) if p["friction"] else np.zeros(2)
        expected = [gravity_free.M(a) @ b + gravity_free.C(a, w) + c * w for a, w, b in zip(q, qd, qdd)]
        assert np.abs(exercises._no_gravity(p, None) - np.array(expected)).max() < 1e-10
    # Figure 11.5(d) at t = 0, as the solver's doctest has it
    assert exercises._periodic(exercises._key(variants[0].params)).round(2)[0].tolist() == [10.03, 27.78]
