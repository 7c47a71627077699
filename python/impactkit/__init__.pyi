# Type stubs of impactkit (the extension _impactkit re-exported); docs/python.md.
from os import PathLike
from typing import Any, Callable, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

__version__: str

ArrayLike = npt.ArrayLike
Progress = Optional[Callable[[float, float], Any]]
PathArg = Union[str, PathLike]

class InputError(ValueError):
    field: str

class NumericalError(RuntimeError): ...
class IoError(OSError): ...

class System:
    def __init__(
        self,
        *,
        M: ArrayLike,
        C: ArrayLike,
        K: ArrayLike,
        W: ArrayLike,
        restitution: ArrayLike,
        g_r: Optional[ArrayLike] = ...,
        forcing: Optional[Union[dict, Sequence[dict]]] = ...,
        gap_offset: Optional[Union[dict, Sequence[dict]]] = ...,
        law: str = "poisson",
        master: Optional[Union[dict, tuple]] = ...,
        slave: Optional[Union[dict, tuple]] = ...,
        name: str = "",
        allow_undamped: bool = False,
        max_dofs: int = 500,
    ) -> None: ...
    @staticmethod
    def from_file(path: PathArg, max_file_size: float = 32.0, max_dofs: int = 500) -> "System": ...
    @staticmethod
    def example(
        name: str,
        *,
        node: Optional[int] = ...,
        beam_stop: Optional[str] = ...,
        modes: Optional[int] = ...,
        contacts: Optional[int] = ...,
        max_dofs: int = 500,
    ) -> "System": ...
    @staticmethod
    def examples() -> list[str]: ...
    @property
    def M(self) -> np.ndarray: ...
    @property
    def C(self) -> np.ndarray: ...
    @property
    def K(self) -> np.ndarray: ...
    @property
    def W(self) -> np.ndarray: ...
    @property
    def g_r(self) -> np.ndarray: ...
    @property
    def G(self) -> np.ndarray: ...
    @property
    def Minv_W(self) -> np.ndarray: ...
    @property
    def restitution(self) -> np.ndarray: ...
    @property
    def dofs(self) -> int: ...
    @property
    def contacts(self) -> int: ...
    @property
    def name(self) -> str: ...
    @property
    def label(self) -> str: ...
    @property
    def law(self) -> str: ...
    @property
    def allow_undamped(self) -> bool: ...
    @property
    def forcing(self) -> list[dict]: ...
    @property
    def gap_offset(self) -> list[dict]: ...
    @property
    def master(self) -> Optional[dict]: ...
    @property
    def slave(self) -> Optional[dict]: ...
    def gap(self, q: ArrayLike, t: float = 0.0) -> np.ndarray: ...
    def to_yaml(self) -> str: ...

class ImpactResult:
    law: str
    restitution: np.ndarray
    closed: list[int]
    gamma_minus: np.ndarray
    gamma_plus: np.ndarray
    Lambda: np.ndarray
    Lambda_C: Optional[np.ndarray]
    Lambda_E: Optional[np.ndarray]
    gamma_C: Optional[np.ndarray]
    T_minus: float
    T_plus: float
    kinematically_consistent: bool
    complementarity_residual: float

def impact(
    system: System,
    gamma_minus: ArrayLike,
    closed: Optional[Sequence[int]] = None,
    law: Optional[str] = None,
    restitution: Optional[ArrayLike] = None,
    consistency_tolerance: float = 1e-12,
) -> ImpactResult: ...

class RunResult:
    columns: list[str]
    table: np.ndarray
    t: np.ndarray
    kind: np.ndarray
    # simulate: the master
    q: np.ndarray
    u: np.ndarray
    g: np.ndarray
    # observe: master (None when the slave replays a log), slave, V (eq. 47), V_i (eq. 53)
    q_m: Optional[np.ndarray]
    u_m: Optional[np.ndarray]
    g_m: Optional[np.ndarray]
    q_s: np.ndarray
    u_s: np.ndarray
    g_s: np.ndarray
    V: Optional[np.ndarray]
    V_i: Optional[np.ndarray]
    events: np.ndarray
    summary: dict[str, Any]
    out: Optional[str]

def simulate(
    system: System,
    *,
    t_end: float,
    out: Optional[PathArg] = None,
    integrator: str = "cvode",
    step: float = 1e-4,
    scheme: str = "v-preserving",
    theta: float = 0.5,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    method: str = "adams",
    max_step: float = 0.0,
    dt_output: float = 0.01,
    zeno_tolerance: float = 1e-5,
    max_events_per_second: int = 20000,
    force: bool = False,
    no_figure: bool = False,
    progress: Progress = None,
) -> RunResult: ...
def observe(
    system: System,
    *,
    t_end: float,
    out: Optional[PathArg] = None,
    events: Optional[Union[PathArg, np.ndarray, RunResult, StudyResult]] = None,
    slave_q0: Optional[ArrayLike] = None,
    slave_u0: Optional[ArrayLike] = None,
    slave_law: Optional[str] = None,
    latency_compensation: float = 0.0,
    gating: str = "none",
    gating_window: float = 10.0,
    gating_floor: float = 0.0,
    gating_memory: int = 16,
    gating_reopen: int = 2,
    gating_move: Union[str, bool] = "off",
    gating_fill: Union[str, bool] = "off",
    gating_sync_v: float = 1e-6,
    integrator: str = "cvode",
    step: float = 1e-4,
    scheme: str = "v-preserving",
    theta: float = 0.5,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    method: str = "adams",
    max_step: float = 0.0,
    dt_output: float = 0.01,
    zeno_tolerance: float = 1e-5,
    max_events_per_second: int = 20000,
    force: bool = False,
    no_figure: bool = False,
    progress: Progress = None,
) -> RunResult: ...

# ---- The studies (python/src/studies.cpp; engineer h29's block) -------------------------------

class StudyResult:
    summary: dict
    out: Optional[str]
    # montecarlo
    trials: dict
    trials_done: int
    trials_failed: int
    complete: bool
    fraction_synchronized: float
    # periodic
    x0: np.ndarray
    guess: np.ndarray
    period: float
    stable: bool
    multipliers: np.ndarray
    monodromy: np.ndarray
    t: np.ndarray
    kind: np.ndarray
    x: np.ndarray
    g: np.ndarray
    # lyapunov
    exponents: np.ndarray
    uncertainty: np.ndarray
    observer_exponent: Optional[float]
    running: Optional[np.ndarray]
    windows: Optional[np.ndarray]
    histogram: Optional[np.ndarray]
    # certify
    verdict: str
    monotone: bool
    L_S: float
    L_Z: float
    agree: bool
    verdict_line: str
    sweep_L_S: Optional[np.ndarray]
    # check
    checks: dict
    passed: bool
    # continuation
    branches: np.ndarray
    special_points: dict
    points: int
    # measure
    events: np.ndarray
    truth: np.ndarray
    record: np.ndarray

def montecarlo(
    system: System,
    *,
    t_end: float,
    trials: int = 100,
    seed: int = 1,
    threads: int = 0,
    slave_box: Optional[ArrayLike] = None,
    slave_gauss: Optional[ArrayLike] = None,
    center: str = "slave",
    vary: Optional[Union[str, Sequence[str]]] = None,
    trials_per_master: int = 0,
    pairs: int = 0,
    sync_tol: float = 1e-6,
    control: str = "none",
    path: str = "auto",
    out: Optional[PathArg] = None,
    resume: bool = False,
    integrator: str = "cvode",
    step: float = 1e-4,
    scheme: str = "v-preserving",
    theta: float = 0.5,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    method: str = "adams",
    max_step: float = 0.0,
    dt_output: float = 0.01,
    zeno_tolerance: float = 1e-5,
    max_events_per_second: int = 20000,
    force: bool = False,
    no_figure: bool = False,
    progress: Progress = None,
) -> StudyResult: ...
def periodic(
    system: System,
    *,
    period_multiple: int = 1,
    x0: Optional[ArrayLike] = None,
    from_run: Optional[float] = None,
    transient_periods: int = 100,
    tolerance: float = 1e-12,
    max_iterations: int = 40,
    grazing_gap_tol: float = 1e-6,
    grazing_velocity_tol: float = 1e-6,
    samples: int = 1000,
    out: Optional[PathArg] = None,
    no_figure: bool = False,
    progress: Progress = None,
) -> StudyResult: ...
def lyapunov(
    system: System,
    *,
    t_end: float,
    transient: float = 0.0,
    exponents: int = 0,
    renormalise: float = 0.5,
    windows: int = 10,
    ft_intervals: int = 10,
    bins: int = 30,
    capture_tol: float = 1e-9,
    checkpoint_every: int = 0,
    observer: bool = False,
    observer_interval: float = 1.0,
    observer_size: float = 1e-6,
    montecarlo: Optional[PathArg] = None,
    out: Optional[PathArg] = None,
    resume: bool = False,
    integrator: str = "exact",
    rtol: float = 1e-10,
    atol: float = 1e-12,
    method: str = "adams",
    max_step: float = 0.0,
    dt_output: float = 0.01,
    zeno_tolerance: float = 1e-5,
    max_events_per_second: int = 20000,
    force: bool = False,
    no_figure: bool = False,
    progress: Progress = None,
) -> StudyResult: ...

def certify(
    system: System,
    *,
    law: Optional[str] = None,
    restitution: Optional[ArrayLike] = None,
    domain: str = "switched",
    closed: Optional[Sequence[int]] = None,
    all_subsets: bool = False,
    samples: int = 100000,
    seed: int = 1,
    margin: bool = False,
    margin_starts: int = 4,
    sweep: bool = False,
    sweep_resolution: int = 101,
    monotonicity_tolerance: float = 1e-9,
    full_dimension_tolerance: float = 1e-9,
    out: Optional[PathArg] = None,
    progress: Progress = None,
) -> StudyResult: ...
def check(
    system: System,
    *,
    t_end: float = 200.0,
    samples: int = 2000,
    seed: int = 1,
    only: Optional[Union[str, Sequence[str]]] = None,
    out: Optional[PathArg] = None,
    force: bool = False,
    progress: Progress = None,
) -> StudyResult: ...

# ---- end of the studies' block ----------------------------------------------------------------

# ---- the sweeping studies (python/src/studies_sweeps.cpp) ------------------------------------

def bifurcation(
    system: System,
    *,
    parameter: str,
    from_: float,
    to: float,
    values: int,
    transient_periods: int = 100,
    sample_periods: int = 50,
    section: str = "strobe",
    direction: str = "up",
    blocks: int = 1,
    coordinate: Optional[str] = None,
    threads: int = 0,
    integrator: str = "exact",
    distinct_tol: float = 1e-6,
    overlay: Optional[PathArg] = None,
    out: Optional[PathArg] = None,
    resume: bool = False,
    no_figure: bool = False,
    progress: Progress = None,
) -> StudyResult: ...
def basins(
    system: System,
    *,
    x_coordinate: str = "q0",
    y_coordinate: str = "u0",
    x_range: ArrayLike = (-1.0, 1.0),
    y_range: ArrayLike = (-1.0, 1.0),
    resolution: ArrayLike = (20, 20),
    transient_periods: int = 200,
    max_period: int = 8,
    tolerance: float = 1e-5,
    orbits: Optional[Union[str, Sequence[str]]] = None,
    parameter: Optional[str] = None,
    value: Optional[float] = None,
    threads: int = 0,
    out: Optional[PathArg] = None,
    resume: bool = False,
    no_figure: bool = False,
    progress: Progress = None,
) -> StudyResult: ...
def robustness(
    system: System,
    *,
    t_end: float,
    jitter: Optional[ArrayLike] = None,
    miss: Optional[ArrayLike] = None,
    false_rate: Optional[ArrayLike] = None,
    latency: Optional[ArrayLike] = None,
    dead_time: Optional[ArrayLike] = None,
    swap: Optional[ArrayLike] = None,
    clock: Optional[ArrayLike] = None,
    latency_known: Optional[ArrayLike] = None,
    gating: Union[str, Sequence[str]] = "none,window",
    gating_window: float = 10.0,
    gating_floor: float = 0.0,
    gating_memory: int = 16,
    gating_reopen: int = 2,
    gating_move: Union[str, bool] = "off",
    gating_fill: Union[str, bool] = "off",
    gating_sync_v: float = 1e-6,
    trials: int = 10,
    seed: int = 1,
    threads: int = 0,
    slave_box: Optional[ArrayLike] = None,
    tail: float = 1.0 / 3.0,
    v_sync: float = 1e-6,
    out: Optional[PathArg] = None,
    resume: bool = False,
    integrator: str = "cvode",
    step: float = 1e-4,
    scheme: str = "v-preserving",
    theta: float = 0.5,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    method: str = "adams",
    max_step: float = 0.0,
    dt_output: float = 0.01,
    zeno_tolerance: float = 1e-5,
    max_events_per_second: int = 20000,
    force: bool = False,
    no_figure: bool = False,
    progress: Progress = None,
) -> StudyResult: ...

# ---- continuation and measure (python/src/studies_continuation.cpp) ---------------------------

def continuation(
    system: System,
    *,
    parameter: str,
    from_: float,
    to: float,
    period_multiple: int = 1,
    x0: Optional[ArrayLike] = None,
    transient_periods: int = 100,
    step: float = 1e-2,
    min_step: float = 1e-7,
    max_step: float = 5e-2,
    max_points: int = 200,
    corrector_tol: float = 1e-11,
    location_tol: float = 1e-10,
    parameter_step: float = 1e-6,
    switch_branches: bool = False,
    switch_eps: float = 1e-3,
    max_period_multiple: int = 16,
    max_branches: int = 8,
    grazing_velocity_tol: float = 1e-6,
    grazing_gap_tol: float = 1e-6,
    grazing_stop: float = 1e-4,
    samples: int = 1000,
    out: Optional[PathArg] = None,
    no_figure: bool = False,
    progress: Progress = None,
) -> StudyResult: ...
continue_ = continuation  # the same function (continue is a Python keyword)
def measure(
    system: System,
    *,
    t_end: Optional[float] = None,
    events: Optional[Union[PathArg, np.ndarray, RunResult, StudyResult]] = None,
    integrator: str = "cvode",
    jitter: float = 0.0,
    jitter_kind: str = "gaussian",
    latency: float = 0.0,
    clock: float = 0.0,
    miss: float = 0.0,
    dead_time: float = 0.0,
    false_rate: float = 0.0,
    false_contact: int = -1,
    swap: float = 0.0,
    seed: int = 1,
    out: Optional[PathArg] = None,
) -> StudyResult: ...
