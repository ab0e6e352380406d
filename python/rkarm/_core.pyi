"""Type stubs for the Rust extension ``rkarm._core`` (crates/rkarm-py)."""

from collections.abc import Callable
from typing import Any, Literal, final

import numpy as np
from numpy.typing import NDArray

from rkarm._raw import RawSolution

__version__: str
MAX_DIGITS: int
DEFAULT_MAX_OUTPUT_BYTES: int
#: The step-size controller presets, name -> (safety, beta, fac_min, fac_max).
STEP_SIZE_CONTROLLERS: dict[str, tuple[float, float, float, float]]
#: The control laws, name -> (formula, [(gain, rule, zero if left out, meaning), ...]).
CONTROL_LAWS: dict[str, tuple[str, list[tuple[str, Literal["finite", "nonnegative"], bool, str]]]]
__all__ = [
    "CONTROL_LAWS",
    "DEFAULT_MAX_OUTPUT_BYTES",
    "MAX_DIGITS",
    "STEP_SIZE_CONTROLLERS",
    "CoreBatch",
    "CoreClosedLoop",
    "CoreMethod",
    "CorePlanarChain",
    "CoreRigidBodyTree",
    "CoreSolver",
    "CoreSystem",
    "CoreTrajectory",
    "DenseSolution",
    "__version__",
    "builtin_method",
    "builtin_method_files",
    "builtin_method_names",
    "chain_convert",
    "control_metrics",
    "exact_order",
    "exact_residuals",
    "float_residuals",
    "method_from_parts",
    "method_from_toml",
    "panic_for_testing",
    "printed_method_files",
    "rooted_trees",
    "simulate_batch",
    "solve_adaptive",
    "solve_fixed",
    "solve_ivp_batch",
]

@final
class CoreMethod:
    @property
    def family(self) -> str: ...
    @property
    def mean(self) -> str | None: ...
    @property
    def mean_coefficients(self) -> list[str]: ...
    @property
    def alpha(self) -> list[str]: ...
    @property
    def beta2(self) -> str | None: ...
    @property
    def name(self) -> str: ...
    @property
    def aliases(self) -> list[str]: ...
    @property
    def title(self) -> str: ...
    @property
    def source(self) -> str: ...
    @property
    def origin(self) -> str: ...
    @property
    def stages(self) -> int: ...
    @property
    def claimed_order(self) -> int: ...
    @property
    def order(self) -> int: ...
    @property
    def fsal(self) -> bool: ...
    @property
    def exact_coefficients(self) -> bool: ...
    @property
    def tolerance(self) -> str | None: ...
    @property
    def a(self) -> list[list[str]]: ...
    @property
    def b(self) -> list[str]: ...
    @property
    def c(self) -> list[str]: ...
    @property
    def embedded(self) -> list[tuple[int, int, list[str]]]: ...
    @property
    def dense(self) -> tuple[int, list[list[str]], list[str], list[list[str]], str] | None: ...
    @property
    def defects(self) -> list[str]: ...

@final
class CoreSystem:
    @staticmethod
    def linear(a: NDArray[np.float64], b: NDArray[np.float64]) -> CoreSystem: ...
    @staticmethod
    def three_body(mu: float) -> CoreSystem: ...
    @staticmethod
    def kepler() -> CoreSystem: ...
    @staticmethod
    def planar_arm(
        chain: CorePlanarChain,
        tau: NDArray[np.float64] | None = None,
        algorithm: str = "auto",
        relative: bool = False,
        base_angle: float = 0.0,
    ) -> CoreSystem: ...
    @staticmethod
    def tree_arm(tree: CoreRigidBodyTree, tau: NDArray[np.float64] | None = None) -> CoreSystem: ...
    @staticmethod
    def compiled(fun: int, n: int, params: list[float], jac: int | None = None) -> CoreSystem: ...
    def with_params(self, params: list[float]) -> CoreSystem: ...
    @property
    def dim(self) -> int: ...
    def rhs(self, t: float, y: NDArray[np.float64]) -> NDArray[np.float64]: ...

@final
class DenseSolution:
    t_min: float
    t_max: float
    n_segments: int
    degree: int
    ts: NDArray[np.float64]
    def __call__(self, t: Any) -> NDArray[np.float64]: ...

@final
class CoreSolver:
    def __new__(
        cls,
        method: CoreMethod,
        fun: Any,
        t0: float,
        t_bound: float,
        y0: NDArray[np.float64],
        rtol: float,
        atol: float | NDArray[np.float64],
        controller: tuple[float, float, float, float],
        estimator: str = "auto",
        first_step: float | None = None,
        max_step: float = ...,
        min_step: float = 0.0,
        max_steps: int = 1000000,
        args: tuple[Any, ...] | None = None,
        second_derivative: str = "exact",
        jac: Any = None,
        jvp: Any = None,
        dfdt: Any = None,
    ) -> CoreSolver: ...
    def step(self) -> bool: ...
    def dense_output(self) -> DenseSolution: ...
    @property
    def t(self) -> float: ...
    @property
    def y(self) -> NDArray[np.float64]: ...
    @property
    def t_bound(self) -> float: ...
    @property
    def t_old(self) -> float | None: ...
    @property
    def step_size(self) -> float | None: ...
    @property
    def next_step_size(self) -> float: ...
    @property
    def status(self) -> str: ...
    @property
    def message(self) -> str: ...
    @property
    def nfev(self) -> int: ...
    @property
    def counts(self) -> tuple[int, int, int]: ...
    @property
    def n(self) -> int: ...

def builtin_method_names() -> list[str]: ...
def builtin_method_files() -> list[tuple[str, str]]: ...
def printed_method_files() -> list[tuple[str, str]]: ...
def builtin_method(name: str) -> CoreMethod: ...
def method_from_toml(text: str, origin: str, strict: bool = True) -> CoreMethod: ...
def method_from_parts(
    name: str,
    a: list[list[str]],
    b: list[str],
    c: list[str] | None,
    claimed_order: int,
    *,
    aliases: list[str] = ...,
    title: str = ...,
    source: str = ...,
    tolerance: str | None = ...,
    embedded: list[tuple[int, list[str]]] = ...,
    strict: bool = ...,
) -> CoreMethod: ...
def solve_fixed(
    method: CoreMethod,
    fun: Any,
    t0: float,
    t1: float,
    y0: NDArray[np.float64],
    h: float,
    t_eval: NDArray[np.float64] | None = None,
    args: tuple[Any, ...] | None = None,
    second_derivative: str = "exact",
    jac: Any = None,
    jvp: Any = None,
    dfdt: Any = None,
    max_output_bytes: int = ...,
) -> RawSolution: ...
def solve_adaptive(
    method: CoreMethod,
    fun: Any,
    t0: float,
    t1: float,
    y0: NDArray[np.float64],
    rtol: float,
    atol: float | NDArray[np.float64],
    controller: tuple[float, float, float, float],
    estimator: str = "auto",
    first_step: float | None = None,
    max_step: float = ...,
    min_step: float = 0.0,
    max_steps: int = 1000000,
    t_eval: NDArray[np.float64] | None = None,
    dense_output: bool = False,
    events: list[Any] | None = None,
    terminal: list[int] | None = None,
    direction: list[float] | None = None,
    args: tuple[Any, ...] | None = None,
    linear_events: list[tuple[list[float], float, int, float]] | None = None,
    second_derivative: str = "exact",
    jac: Any = None,
    jvp: Any = None,
    dfdt: Any = None,
    max_output_bytes: int = ...,
) -> RawSolution: ...
def rooted_trees(max_order: int) -> list[tuple[int, list[int], int, int, str]]: ...
def exact_residuals(
    a: list[list[str]], b: list[str], max_order: int, alpha: list[str] | None = None, beta2: str | None = None
) -> list[str]: ...
def exact_order(
    a: list[list[str]],
    b: list[str],
    max_order: int,
    tol: str,
    alpha: list[str] | None = None,
    beta2: str | None = None,
) -> int: ...
def float_residuals(a: NDArray[np.float64], b: NDArray[np.float64], max_order: int) -> NDArray[np.float64]: ...
def panic_for_testing() -> None: ...

# -- rkarm.models (crates/rkarm-py/src/models.rs) ---------------------------------
# State arguments: shape (n,) for one state or (B, n) for a batch; any array-like.

@final
class CorePlanarChain:
    def __new__(cls, masses: list[float], lengths: list[float], g: float = 9.81) -> CorePlanarChain: ...
    @property
    def n(self) -> int: ...
    @property
    def masses(self) -> list[float]: ...
    @property
    def lengths(self) -> list[float]: ...
    @property
    def g(self) -> float: ...
    @property
    def tail_masses(self) -> list[float]: ...
    def positions(self, theta: Any) -> NDArray[np.float64]: ...
    def frame_origins(self, theta: Any) -> NDArray[np.float64]: ...
    def end_effector(self, theta: Any) -> NDArray[np.float64]: ...
    def velocities(self, theta: Any, dtheta: Any) -> NDArray[np.float64]: ...
    def kinetic_energy(self, theta: Any, dtheta: Any) -> float | NDArray[np.float64]: ...
    def potential_energy(self, theta: Any) -> float | NDArray[np.float64]: ...
    def energy(self, theta: Any, dtheta: Any) -> float | NDArray[np.float64]: ...
    def mass_matrix(self, theta: Any) -> NDArray[np.float64]: ...
    def bias(self, theta: Any, dtheta: Any) -> NDArray[np.float64]: ...
    def gravity(self, theta: Any) -> NDArray[np.float64]: ...
    def forward_dynamics(
        self, theta: Any, dtheta: Any, tau: Any | None = None, algorithm: str = "auto"
    ) -> NDArray[np.float64]: ...
    def inverse_dynamics(self, theta: Any, dtheta: Any, ddtheta: Any) -> NDArray[np.float64]: ...
    def state_jacobian(
        self, theta: Any, dtheta: Any, tau: Any | None = None, algorithm: str = "auto"
    ) -> NDArray[np.float64]: ...
    def input_jacobian(
        self, theta: Any, dtheta: Any, tau: Any | None = None, algorithm: str = "auto"
    ) -> NDArray[np.float64]: ...

@final
class CoreRigidBodyTree:
    @staticmethod
    def from_urdf(
        path: str,
        base_link: str | None = None,
        tip_links: list[str] | None = None,
        gravity: list[float] = ...,
        locked_joints: list[str] = ...,
        damping: bool = False,
    ) -> CoreRigidBodyTree: ...
    @property
    def n(self) -> int: ...
    @property
    def name(self) -> str: ...
    @property
    def masses(self) -> list[float]: ...
    @property
    def damping(self) -> list[float]: ...
    @property
    def gravity_vector(self) -> list[float]: ...
    @property
    def joints(self) -> list[tuple[str, float, float, float, float, float, float]]: ...
    @property
    def links(self) -> list[tuple[str, int | None]]: ...
    def frame_origins(self, theta: Any) -> NDArray[np.float64]: ...
    def kinetic_energy(self, theta: Any, dtheta: Any) -> float | NDArray[np.float64]: ...
    def potential_energy(self, theta: Any) -> float | NDArray[np.float64]: ...
    def energy(self, theta: Any, dtheta: Any) -> float | NDArray[np.float64]: ...
    def mass_matrix(self, theta: Any) -> NDArray[np.float64]: ...
    def bias(self, theta: Any, dtheta: Any) -> NDArray[np.float64]: ...
    def gravity(self, theta: Any) -> NDArray[np.float64]: ...
    def forward_dynamics(self, theta: Any, dtheta: Any, tau: Any | None = None) -> NDArray[np.float64]: ...
    def inverse_dynamics(self, theta: Any, dtheta: Any, ddtheta: Any) -> NDArray[np.float64]: ...

def chain_convert(kind: str, x: Any, n: int | None = None, name: str = "x") -> NDArray[np.float64]: ...

@final
class CoreClosedLoop:
    def __new__(
        cls,
        chain: CorePlanarChain | CoreRigidBodyTree,
        law: str,
        gains: dict[str, list[float]],
        target: list[float],
        path: tuple[list[float], float, float] | None = None,
        torque_limit: list[float] | None = None,
        period: float | None = None,
        model: CorePlanarChain | CoreRigidBodyTree | None = None,
        max_rate: float = ...,
        compiled: tuple[int, list[float]] | None = None,
        external: tuple[int, list[float]] | None = None,
    ) -> CoreClosedLoop: ...
    def with_gains(self, gains: dict[str, NDArray[np.float64]]) -> list[CoreClosedLoop]: ...
    @property
    def dim(self) -> int: ...
    def system(self) -> CoreSystem: ...
    def simulate(
        self,
        method: CoreMethod,
        t0: float,
        t1: float,
        u0: NDArray[np.float64],
        h: float | None = None,
        adaptive: tuple[Any, ...] | None = None,
        t_eval: NDArray[np.float64] | None = None,
        max_output_bytes: int = ...,
        progress: Callable[[float], object] | None = None,
    ) -> CoreTrajectory: ...

@final
class CoreTrajectory:
    """A closed-loop run as the core computed it: arrays (component, time)."""

    @property
    def t(self) -> NDArray[np.float64]: ...
    @property
    def u(self) -> NDArray[np.float64]: ...
    @property
    def tau(self) -> NDArray[np.float64]: ...
    @property
    def tau_hat(self) -> NDArray[np.float64]: ...
    @property
    def ddtheta(self) -> NDArray[np.float64]: ...
    @property
    def reference(self) -> NDArray[np.float64]: ...
    @property
    def u_end(self) -> NDArray[np.float64]: ...
    @property
    def nfev(self) -> int: ...
    @property
    def nsteps(self) -> int: ...
    @property
    def naccept(self) -> int: ...
    @property
    def nreject(self) -> int: ...
    @property
    def samples(self) -> int: ...
    @property
    def status(self) -> int: ...
    @property
    def message(self) -> str: ...
    @property
    def t_stop(self) -> float: ...

def control_metrics(
    t: NDArray[np.float64], theta: NDArray[np.float64], tau: NDArray[np.float64], target: list[float]
) -> list[dict[str, float]]: ...
def simulate_batch(
    method: CoreMethod,
    loops: list[CoreClosedLoop],
    t0: float,
    t1: float,
    u0: NDArray[np.float64],
    h: float | None = None,
    adaptive: tuple[Any, ...] | None = None,
    t_eval: NDArray[np.float64] | None = None,
    threads: int = 0,
    progress: Callable[[int], object] | None = None,
) -> CoreBatch: ...
def solve_ivp_batch(
    method: CoreMethod,
    systems: list[CoreSystem],
    t0: float,
    t1: float,
    y0: NDArray[np.float64],
    h: float | None = None,
    adaptive: tuple[Any, ...] | None = None,
    t_eval: NDArray[np.float64] | None = None,
    threads: int = 0,
    progress: Callable[[int], object] | None = None,
    second_derivative: str = "exact",
) -> dict[str, Any]: ...

@final
class CoreBatch:
    """The runs of a batch as the core computed them, one row per run."""

    @property
    def metrics(self) -> dict[str, NDArray[np.float64]]: ...
    @property
    def u_end(self) -> NDArray[np.float64]: ...
    @property
    def status(self) -> NDArray[np.int32]: ...
    @property
    def message(self) -> list[str]: ...
    @property
    def t_stop(self) -> NDArray[np.float64]: ...
    @property
    def nsteps(self) -> NDArray[np.uint64]: ...
    @property
    def nfev(self) -> NDArray[np.uint64]: ...
    @property
    def t(self) -> NDArray[np.float64] | None: ...
    @property
    def u(self) -> NDArray[np.float64] | None: ...
    @property
    def tau(self) -> NDArray[np.float64] | None: ...
