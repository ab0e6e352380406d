"""Smoke test of an installed wheel: run from outside the source tree, so `import rkarm` is the wheel's."""

import pathlib

import numpy as np

import rkarm

here = pathlib.Path(rkarm.__file__).resolve()
assert "site-packages" in here.parts, f"rkarm imported from {here}, not from the installed wheel"
res = rkarm.solve_ivp(lambda t, y: -y, (0.0, 1.0), [1.0], method="RK4", h=0.01)
err = abs(res.y[0, -1] - np.exp(-1.0))
assert res.success and err < 1e-9, (res.status, err)
assert rkarm.method("RK-Butcher").order == 5
print(f"smoke: rkarm from {here.parent}; RK4 error {err:.2e}")
