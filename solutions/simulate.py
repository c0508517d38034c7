"""Forward-dynamics simulation (notes section 11.3, eq. 11.3): integrate ẋ = f(x, u).

Two sources of f: the state-space form of Lagrangian equations of motion (`simulate_eom`:
symbolic ones from `lagrange`, lambdified, or their compiled `numeric_eom.NumericEOM`
form, which needs no sympy), and a `Robot` description through the numeric U-matrix
dynamics of `dynamics.forward_dynamics` (`simulate_robot`).  Both integrate with
`scipy.integrate.solve_ivp` using the 8th-order Dormand-Prince method (DOP853) at
rtol = atol = 1e-10 by default: tight enough that an undamped arm conserves its energy to
about 1e-8 of its scale over the notes' time spans, which is what the energy tests check.
``method="dopri5"`` integrates with `ode.dormand_prince` instead, the 5(4) pair in numpy
alone, for callers that must not pay for importing scipy (0.5 CPU-s).
Each result carries the kinetic and potential energy at every sample.  The worked examples
of chapter 11 (Figures 11.2, 11.4, 11.5) are one call each for plotting.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, TypeAlias

import numpy as np

from . import dynamics, lagrange, ode
from ._types import ArrayLike, FloatArray
from .dynamics import SingularMassMatrixError
from .numeric_eom import EXAMPLE_11_1, TABLE_11_1, Inputs, NumericEOM, NumericTerms
from .robot import Robot

if TYPE_CHECKING:
    from .lagrange import EquationsOfMotion, Parameters

__all__ = [
    "SimulationError",
    "SingularMassMatrixError",
    "Simulation",
    "DEFAULT_RTOL",
    "DEFAULT_ATOL",
    "OWN_METHOD",
    "TABLE_11_1_DAMPING",
    "integrate",
    "simulate_eom",
    "robot_state_space_function",
    "robot_energy",
    "simulate_robot",
    "example_11_1",
    "example_11_3",
    "example_11_4_motion",
    "example_11_4",
]

DEFAULT_RTOL = 1e-10
DEFAULT_ATOL = 1e-10
DEFAULT_METHOD = "DOP853"  # high order: few steps at tight tolerances for smooth arm dynamics
OWN_METHOD = "dopri5"  # ode.dormand_prince: no scipy to import

# viscous friction c1, c2 of the Table 11.1 joints, Nms/rad (the robot schema has no key for it)
TABLE_11_1_DAMPING = (TABLE_11_1["c1"], TABLE_11_1["c2"])

# Joint torques/forces of a `Robot`: None (zero), fixed values, or tau(t, q, qd).
JointInputs: TypeAlias = ArrayLike | Callable[[float, FloatArray, FloatArray], ArrayLike] | None


class SimulationError(RuntimeError):
    """The integrator could not finish (its message is passed on)."""


@dataclass(frozen=True)
class Simulation:
    """Samples of a simulated motion: times (T,), q and qd (T, n), energies (T,)."""

    t: FloatArray
    q: FloatArray
    qd: FloatArray
    kinetic_energy: FloatArray
    potential_energy: FloatArray

    @property
    def energy(self) -> FloatArray:
        """Total mechanical energy K + P at each sample."""
        return self.kinetic_energy + self.potential_energy

    @property
    def x(self) -> FloatArray:
        """The states x = [q, qd] (eq. 11.3), shape (T, 2n)."""
        return np.concatenate([self.q, self.qd], axis=-1)


def _times(t_final: float, t_eval: ArrayLike | None) -> FloatArray:
    if not np.isfinite(t_final) or t_final <= 0:
        raise ValueError(f"t_final must be a positive number of seconds, got {t_final}")
    if t_eval is None:
        return np.linspace(0.0, t_final, round(100 * t_final) + 1)  # 100 samples per second
    t_eval = np.asarray(t_eval, dtype=float)
    if t_eval.ndim != 1 or t_eval.min() < 0 or t_eval.max() > t_final or np.any(np.diff(t_eval) <= 0):
        raise ValueError(f"t_eval must increase strictly within [0, t_final = {t_final}] s")
    return t_eval


def integrate(
    f: Callable[[float, FloatArray], ArrayLike],
    x0: ArrayLike,
    t_final: float,
    *,
    t_eval: ArrayLike | None = None,
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
    method: str = DEFAULT_METHOD,
) -> tuple[FloatArray, FloatArray]:
    """Samples (t, x) of the solution of ẋ = f(t, x), x(0) = x0, from 0 to t_final.

    `method` is one of `scipy.integrate.solve_ivp`'s, or `OWN_METHOD` ("dopri5") for
    `ode.dormand_prince`, which needs no scipy.  A `SingularMassMatrixError` raised by f is
    passed on with the time it happened at.

    >>> t, x = integrate(lambda t, x: -x, [1.0], 1.0, t_eval=[0.0, 1.0])
    >>> x[:, 0].round(8)
    array([1.        , 0.36787944])
    >>> integrate(lambda t, x: -x, [1.0], 1.0, t_eval=[0.0, 1.0], method="dopri5")[1][:, 0].round(8)
    array([1.        , 0.36787944])
    """
    t_eval = _times(t_final, t_eval)
    x0 = np.asarray(x0, dtype=float).reshape(-1)
    time = [0.0]

    def tracked(t: float, x: FloatArray) -> ArrayLike:
        time[0] = t
        return f(t, x)

    if method == OWN_METHOD:
        try:
            return t_eval, ode.dormand_prince(tracked, x0, t_eval, rtol=rtol, atol=atol)
        except SingularMassMatrixError as exc:
            raise SingularMassMatrixError(f"at t = {time[0]:.6g} s: {exc}") from exc
        except ode.IntegrationError as exc:
            raise SimulationError(str(exc)) from exc

    from scipy.integrate import solve_ivp  # 0.5 CPU-s to import: only where a run integrates

    try:
        solution = solve_ivp(tracked, (0.0, float(t_final)), x0, method=method, t_eval=t_eval, rtol=rtol, atol=atol)
    except SingularMassMatrixError as exc:
        raise SingularMassMatrixError(f"at t = {time[0]:.6g} s: {exc}") from exc
    if solution.status != 0:
        raise SimulationError(f"integration stopped at t = {solution.t[-1]:.6g} s: {solution.message}")
    return solution.t, solution.y.T


def simulate_eom(
    eom: EquationsOfMotion | NumericEOM,
    parameters: Parameters,
    q0: ArrayLike,
    qd0: ArrayLike,
    t_final: float,
    *,
    inputs: Inputs = None,
    t_eval: ArrayLike | None = None,
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
    method: str = DEFAULT_METHOD,
) -> Simulation:
    """Forward dynamics of equations of motion (eq. 11.3) from q(0) = q0, q̇(0) = qd0.

    `eom` is symbolic (`lagrange.EquationsOfMotion`) or compiled (`numeric_eom.NumericEOM`,
    which with ``method="dopri5"`` simulates without sympy or scipy).  `inputs` are the
    values of `eom.inputs` (None: zero; an array; or u(t, x)); the friction terms in `eom.Q`
    act on their own.  Example 11.1, free fall from θ1 = 0 for one second:

    >>> from robocourse.solutions.lagrange import single_link_eom, compiled, EXAMPLE_11_1
    >>> run = simulate_eom(single_link_eom(), EXAMPLE_11_1, [0.0], [0.0], 1.0, t_eval=[0.0, 1.0])
    >>> np.degrees(run.q[-1]).round(1)
    array([-120.8])
    >>> run = simulate_eom(compiled(single_link_eom()), EXAMPLE_11_1, [0.0], [0.0], 1.0, t_eval=[0.0, 1.0],
    ...                    method="dopri5")
    >>> np.degrees(run.q[-1]).round(1)
    array([-120.8])
    """
    n = eom.n
    q0, qd0 = _initial(q0, n, "q0"), _initial(qd0, n, "qd0")
    terms: NumericTerms
    if isinstance(eom, NumericEOM):
        f = eom.state_space_function(parameters, inputs)
        terms = eom.terms(parameters)
    else:
        f = lagrange.state_space_function(eom, parameters, inputs)
        terms = lagrange.numeric_terms(eom, parameters)
    t, x = integrate(f, np.concatenate([q0, qd0]), t_final, t_eval=t_eval, rtol=rtol, atol=atol, method=method)
    q, qd = x[:, :n], x[:, n:]
    kinetic = np.array([terms.kinetic(a, b) for a, b in zip(q, qd)])
    potential = np.array([terms.potential(a) for a in q])
    return Simulation(t=t, q=q, qd=qd, kinetic_energy=kinetic, potential_energy=potential)


def _initial(value: ArrayLike, n: int, name: str) -> FloatArray:
    value = np.asarray(value, dtype=float).reshape(-1)
    if value.shape != (n,) or not np.all(np.isfinite(value)):
        raise ValueError(f"{name} must be {n} finite number(s), got {value.tolist()}")
    return value


def _damping(robot: Robot, damping: ArrayLike | None) -> FloatArray:
    c = np.zeros(robot.n) if damping is None else np.asarray(damping, dtype=float).reshape(-1)
    if c.shape != (robot.n,) or np.any(c < 0):
        raise ValueError(
            f"damping must be {robot.n} non-negative viscous coefficients (N m s/rad or N s/m), got {c.tolist()}"
        )
    return c


def robot_state_space_function(
    robot: Robot, tau: JointInputs = None, damping: ArrayLike | None = None
) -> Callable[[float, FloatArray], FloatArray]:
    """f(t, x) = [q̇; M⁻¹(τ - c q̇ - C - G)] for a `Robot` by the numeric dynamics (eqs. 8.5, 11.3).

    `tau` is None (no input), an array of joint torques/forces, or a callable tau(t, q, qd);
    `damping` the viscous coefficients c_i of the joints (their torque is -c_i q̇_i).
    """
    n = robot.n
    c = _damping(robot, damping)
    tau_of: Callable[[float, FloatArray, FloatArray], ArrayLike]
    if tau is None:
        tau_of = lambda t, q, qd: np.zeros(n)  # noqa: E731
    elif callable(tau):
        tau_of = tau
    else:
        fixed = _initial(tau, n, "tau")
        tau_of = lambda t, q, qd: fixed  # noqa: E731

    def f(t: float, x: FloatArray) -> FloatArray:
        q, qd = x[:n], x[n:]
        applied = np.asarray(tau_of(t, q, qd), dtype=float) - c * qd
        try:
            qdd = dynamics.forward_dynamics(robot, q, qd, applied)
        except SingularMassMatrixError as exc:
            raise SingularMassMatrixError(
                f"{exc} (state q = {np.round(q, 6).tolist()}, qd = {np.round(qd, 6).tolist()})"
            ) from exc
        return np.concatenate([qd, qdd])

    return f


def robot_energy(robot: Robot, q: ArrayLike, qd: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """(K, P) with K = ½ q̇ᵀ M(q) q̇ and P the potential energy of gravity, for (..., n) states.

    >>> from robocourse.robots import load_robot
    >>> K, P = robot_energy(load_robot("two_link_table111"), [np.pi / 2, 0.0], [0.0, 0.0])
    >>> float(K), float(P.round(3))
    (0.0, 78.48)
    """
    q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
    M = dynamics.mass_matrix(robot, q)
    K: FloatArray = 0.5 * np.einsum("...i,...ij,...j->...", qd, M, qd)
    return K, dynamics.potential_energy(robot, q)


def simulate_robot(
    robot: Robot,
    q0: ArrayLike,
    qd0: ArrayLike,
    t_final: float,
    *,
    tau: JointInputs = None,
    damping: ArrayLike | None = None,
    t_eval: ArrayLike | None = None,
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
) -> Simulation:
    """Forward dynamics of a `Robot` with joint inputs `tau` and viscous joint `damping`.

    >>> from robocourse.robots import load_robot
    >>> arm = load_robot("two_link_table111")
    >>> run = simulate_robot(arm, [0.0, 0.0], [0.0, 0.0], 1.0, damping=TABLE_11_1_DAMPING)
    >>> run.q.shape, bool(np.all(np.diff(run.energy) < 1e-9))
    ((101, 2), True)
    """
    n = robot.n
    q0, qd0 = _initial(q0, n, "q0"), _initial(qd0, n, "qd0")
    f = robot_state_space_function(robot, tau, damping)
    t, x = integrate(f, np.concatenate([q0, qd0]), t_final, t_eval=t_eval, rtol=rtol, atol=atol)
    q, qd = x[:, :n], x[:, n:]
    K, P = robot_energy(robot, q, qd)
    return Simulation(t=t, q=q, qd=qd, kinetic_energy=K, potential_energy=P)


# --- the examples of chapter 11, ready to plot ----------------------------------------------


def example_11_1(t_final: float = 6.0, t_eval: ArrayLike | None = None) -> Simulation:
    """Figure 11.2: the single link of Example 11.1 falling freely from rest at θ1 = 0 (τ1 = 0).

    >>> run = example_11_1()
    >>> float(np.degrees(run.q[:, 0].min()).round(1))     # first swing, at t = 0.83 s
    -129.0
    >>> float(np.degrees(run.q[-1, 0]).round(1))          # settling about hanging down, -90°
    -89.7
    """
    return simulate_eom(lagrange.single_link_eom(), EXAMPLE_11_1, [0.0], [0.0], t_final, t_eval=t_eval)


def example_11_3(t_final: float = 10.0, t_eval: ArrayLike | None = None, q0: ArrayLike = (0.0, 0.0)) -> Simulation:
    """Figure 11.4: free fall of the Table 11.1 arm with joint friction, τ = 0, from rest.

    The notes do not print the initial angles; the arm is released stretched out
    horizontally (θ1 = θ2 = 0), as the single link of Example 11.1 is.

    >>> run = example_11_3()
    >>> np.degrees(run.q.min(axis=0)).round(1), np.degrees(run.q.max(axis=0)).round(1)
    (array([-168. ,  -38.1]), array([ 0. , 29.2]))
    """
    return simulate_eom(lagrange.two_link_eom(), TABLE_11_1, q0, [0.0, 0.0], t_final, t_eval=t_eval)


def example_11_4_motion(t: ArrayLike, omega: float = np.pi) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The desired motion of Example 11.4 at times t: q, q̇, q̈, each of shape (T, 2).

    θ1 = π/4 sin(ωt), θ2 = π/8 + π/4 sin(ωt + π/6), period T = 2 s (ω = π rad/s).
    """
    t = np.asarray(t, dtype=float)[..., None]  # (T, 1): broadcasts against the two joints
    phase = np.array([0.0, np.pi / 6])
    offset = np.array([0.0, np.pi / 8])
    amplitude = np.pi / 4
    q = offset + amplitude * np.sin(omega * t + phase)
    qd = amplitude * omega * np.cos(omega * t + phase)
    qdd = -amplitude * omega**2 * np.sin(omega * t + phase)
    return q, qd, qdd


def example_11_4(
    t: ArrayLike | None = None,
    omega: float = np.pi,
    friction: bool = True,
    eom: EquationsOfMotion | NumericEOM | None = None,
) -> tuple[FloatArray, FloatArray]:
    """Figure 11.5(d): motor torques τ = M q̈ + C + G (+ c q̇) for Example 11.4's motion (eq. 11.17).

    The arm is Example 11.3's, so with `friction` the torques also overcome the joint
    friction c_i q̇_i of Table 11.1 (about 1.2 N m at most; the notes do not say either way).
    Returns (t, tau) with tau of shape (T, 2).  `eom` is the arm's equations of motion if the
    caller has them already (`two_link_eom()`, derived here otherwise: seconds of sympy), or
    their compiled `NumericEOM` (then no sympy is imported).

    >>> t, tau = example_11_4([0.0])
    >>> tau.round(2)
    array([[10.03, 27.78]])
    """
    t = np.linspace(0.0, 2 * np.pi / omega, 201) if t is None else np.asarray(t, dtype=float)
    q, qd, qdd = example_11_4_motion(t, omega)
    if isinstance(eom, NumericEOM):
        terms = eom.terms(TABLE_11_1)
    else:
        terms = lagrange.numeric_terms(lagrange.two_link_eom() if eom is None else eom, TABLE_11_1)
    c = np.array(TABLE_11_1_DAMPING) if friction else np.zeros(2)
    tau = np.array([terms.M(a) @ b + terms.C(a, v) + terms.G(a) + c * v for a, v, b in zip(q, qd, qdd)]).reshape(-1, 2)
    return t, tau
