"""Reference solvers for every method of the lecture notes: pure numpy/sympy, no I/O.

Modules follow the chapters: `transforms` and `kinematics` (ch. 2), `euler`, `ik` (ch. 2),
`jacobian` (ch. 3), `trajectory` (ch. 4), `derivatives` (ch. 6), `inertia` (ch. 7),
`dynamics` (ch. 8-10, trace formulas) and `newton_euler` (its independent check),
`virtual_work` (ch. 9), `lagrange` (ch. 11) with `numeric_eom` (its equations as plain numeric
functions, no sympy) and `simulate` (forward dynamics, integrated by scipy or by `ode`, a
numpy-only Dormand-Prince), `linalg` (appendix A).
`solutions` imports nothing else of robocourse.
"""

from .robot import Link, Robot, RobotDescriptionError, inertia_tensor  # noqa: F401
