"""An adaptive Runge-Kutta integrator for ẋ = f(t, x) in numpy alone: Dormand-Prince 5(4).

The forward-dynamics exercises need a few hundred steps of a small system; importing
scipy's integrators costs more CPU than that (about 0.5 s).  This is the Dormand-Prince
pair of orders 5 and 4 (J. R. Dormand and P. J. Prince, "A family of embedded Runge-Kutta
formulae", J. Comp. Appl. Math. 6, 1980) with the usual controller: the local error
estimate of the embedded 4th-order solution, weighted by ``atol + rtol |x|`` and taken as
a root mean square over the components, must be below one; the next step is scaled by
``0.9 err^(-1/5)`` within [0.2, 10] (never grown right after a rejection).  The first step
is chosen from the size of x(0), f(0, x(0)) and an estimate of the second derivative
(E. Hairer, S. P. Nørsett and G. Wanner, "Solving Ordinary Differential Equations I",
section II.4).  Samples between the steps come from the method's 4th-order continuous
extension (L. F. Shampine, "Some practical Runge-Kutta formulas", Math. Comp. 46, 1986), so
the steps are not shortened to land on the requested times.  This is the scheme of
`scipy.integrate.solve_ivp(method="RK45")`, and the tests check the two agree.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from ._types import ArrayLike, FloatArray

__all__ = ["IntegrationError", "dormand_prince"]

# The Butcher tableau: nodes C, stage weights A, the 5th-order weights B, and E = B - B̂ (the
# 4th-order embedded solution's weights, last stage included), whose combination is the error.
_C = (0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0)
_A = (
    (),
    (1 / 5,),
    (3 / 40, 9 / 40),
    (44 / 45, -56 / 15, 32 / 9),
    (19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729),
    (9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656),
)
_B = np.array([35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84])
_E = np.array([-71 / 57600, 0.0, 71 / 16695, -71 / 1920, 17253 / 339200, -22 / 525, 1 / 40])
_A_ROWS = [np.array(row) for row in _A]
# Shampine's continuous extension: x(t_old + θh) = x_old + h Σ_i k_i (P θ-powers)_i, θ in [0, 1]
_P = np.array(
    [
        [1.0, -8048581381 / 2820520608, 8663915743 / 2820520608, -12715105075 / 11282082432],
        [0.0, 0.0, 0.0, 0.0],
        [0.0, 131558114200 / 32700410799, -68118460800 / 10900136933, 87487479700 / 32700410799],
        [0.0, -1754552775 / 470086768, 14199869525 / 1410260304, -10690763975 / 1880347072],
        [0.0, 127303824393 / 49829197408, -318862633887 / 49829197408, 701980252875 / 199316789632],
        [0.0, -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844],
        [0.0, 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423],
    ]
)
_SAFETY, _MIN_FACTOR, _MAX_FACTOR = 0.9, 0.2, 10.0
_ERROR_EXPONENT = -1 / 5  # one over (the lower order + 1)


class IntegrationError(RuntimeError):
    """The integrator could not go on (its step became too small for the arithmetic)."""


def _rms(v: FloatArray) -> float:
    return math.sqrt(float(np.dot(v, v)) / v.size)


def _first_step(
    f: Callable[[float, FloatArray], FloatArray], t0: float, x0: FloatArray, f0: FloatArray, rtol: float, atol: float
) -> float:
    scale = atol + np.abs(x0) * rtol
    d0, d1 = _rms(x0 / scale), _rms(f0 / scale)
    h0 = 1e-6 if d0 < 1e-5 or d1 < 1e-5 else 0.01 * d0 / d1
    f1 = f(t0 + h0, x0 + h0 * f0)
    d2 = _rms((f1 - f0) / scale) / h0
    flat = d1 <= 1e-15 and d2 <= 1e-15  # no scale to go by: a small step relative to the first guess
    h1 = max(1e-6, h0 * 1e-3) if flat else (0.01 / max(d1, d2)) ** (-_ERROR_EXPONENT)
    return min(100 * h0, h1)


def dormand_prince(
    f: Callable[[float, FloatArray], ArrayLike],
    x0: ArrayLike,
    t_eval: ArrayLike,
    *,
    t0: float = 0.0,
    rtol: float = 1e-6,
    atol: float = 1e-9,
) -> FloatArray:
    """The solution of ẋ = f(t, x), x(t0) = x0 at the times `t_eval` (increasing, from t0 on).

    Returns an array of shape (len(t_eval), len(x0)).  Errors that f raises are passed on;
    an `IntegrationError` says where the step size fell below what the arithmetic resolves.

    >>> x = dormand_prince(lambda t, x: -x, [1.0], [0.0, 1.0], rtol=1e-10, atol=1e-12)
    >>> x[:, 0].round(10)
    array([1.        , 0.36787944])
    >>> float(abs(x[1, 0] - np.exp(-1.0))) < 1e-9
    True
    """
    times = np.asarray(t_eval, dtype=float).reshape(-1)
    x = np.asarray(x0, dtype=float).reshape(-1).copy()
    if times.size and (times[0] < t0 or np.any(np.diff(times) <= 0)):
        raise ValueError(f"t_eval must increase strictly from t0 = {t0} on")
    if not (rtol > 0 and atol >= 0):
        raise ValueError(f"need rtol > 0 and atol >= 0, got rtol = {rtol}, atol = {atol}")

    def rate(t: float, state: FloatArray) -> FloatArray:
        return np.asarray(f(t, state), dtype=float).reshape(x.shape)

    out = np.empty((times.size, x.size))
    pending = 0  # the first requested time not yet sampled
    while pending < times.size and times[pending] == t0:
        out[pending] = x
        pending += 1
    if pending == times.size:
        return out
    t_final = float(times[-1])
    t = float(t0)
    K = np.empty((7, x.size))  # the stage derivatives of one step
    K[0] = rate(t, x)
    h = _first_step(rate, t, x, K[0], rtol, atol)
    while pending < times.size:
        min_step = 10 * abs(math.nextafter(t, math.inf) - t)
        h = min(max(h, min_step), t_final - t)
        rejected = False
        while True:  # shrink h until the step's error is acceptable
            if h < min_step:
                raise IntegrationError(
                    f"integration stopped at t = {t:.6g} s: the step size fell below the arithmetic's resolution"
                )
            for s in range(1, 6):
                K[s] = rate(t + _C[s] * h, x + h * (_A_ROWS[s] @ K[:s]))
            x_new = x + h * (_B @ K[:6])
            t_new = t + h if t_final - (t + h) > min_step else t_final
            K[6] = rate(t_new, x_new)
            scale = atol + np.maximum(np.abs(x), np.abs(x_new)) * rtol
            error = _rms(h * (_E @ K) / scale)
            if error < 1:
                factor = _MAX_FACTOR if error == 0 else min(_MAX_FACTOR, _SAFETY * error**_ERROR_EXPONENT)
                if rejected:
                    factor = min(1.0, factor)
                break
            h *= max(_MIN_FACTOR, _SAFETY * error**_ERROR_EXPONENT)
            rejected = True
        # sample the requested times in (t, t_new] from the continuous extension
        end = pending
        while end < times.size and times[end] <= t_new:
            end += 1
        if end > pending:
            theta = (times[pending:end] - t) / (t_new - t)
            powers = np.cumprod(np.repeat(theta[:, None], 4, axis=1), axis=1)  # θ, θ², θ³, θ⁴
            out[pending:end] = x + (t_new - t) * (powers @ (K.T @ _P).T)
            pending = end
        h = (t_new - t) * factor
        t, x = t_new, x_new
        K[0] = K[6]  # first same as last: the new step's first stage is known
    return out
