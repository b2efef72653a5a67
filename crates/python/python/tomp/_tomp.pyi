"""Type stubs of the compiled extension `tomp._tomp` (use the `tomp` package)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from os import PathLike
from typing import Any, Literal, NoReturn, NotRequired, TypedDict

import numpy as np
import numpy.typing as npt

ArrayLike = npt.ArrayLike
F64 = npt.NDArray[np.float64]
State = tuple[F64, F64, F64]
"""(q, qd, qdd): arrays of shape (dof,), or (len(t), dof) for an array of times."""
Query = tuple[ArrayLike, ArrayLike, float] | Mapping[str, Any]
IkKind = Literal["opw", "ur", "numeric"]
"""The inverse-kinematics solvers of a scenario's `[robot] ik`."""

__version__: str

# Settings dictionaries (stub-only types: `from tomp._tomp import PlanSettings` under
# `typing.TYPE_CHECKING`). The keys are the serde fields of the Rust settings structs; every key
# is optional in an argument (it is overlaid on the Rust defaults, nested dicts merge), an unknown
# key or a value of the wrong type is a ValueError. The `settings` properties return every key.
# Enums are spelt as serde spells them: a unit variant as its name ("Structured"), a variant
# with fields as a one-key dict ({"Clustered": {"strength": 0.3}}).

class OptimalSettings(TypedDict, total=False):
    """Settings of the optimal planner (`tomp_optimal::Settings`): `tomp.optimal(settings=...)`,
    `OptimalResult.settings`, PlanSettings' `fallback_settings`."""

    intervals: int
    """Transcription intervals N. Default 32."""
    torque_scale: float
    """Torque limit scale in (0, 1] (backoff). Default 1."""
    jerk_limit: float
    """Jerk limit of every joint when `jerk_limits` is None (rad/s³). Default 5000."""
    jerk_limits: list[float] | None
    """Per-joint jerk limits, length nv (rad/s³); overrides `jerk_limit`. Default None."""
    jerk_penalty: float
    """Weight of the jerk regulariser. Default 1e-6."""
    max_iterations: int
    """SQP iterations per attempt. Default 80."""
    max_refinements: int
    """Sampled-check refinements. Default 6."""
    tol_step: float
    """Convergence: relative change of the time variable. Default 2e-5."""
    tol_feasibility: float
    """Convergence: largest scaled constraint violation at the knots. Default 3e-4."""
    check_dt: float
    """Sampling period of the post-solve check (s). Default 1e-3."""
    check_tolerance: float
    """Largest sampled utilisation the check accepts. Default 1.001."""
    retries: int
    """Extra attempts from a slower start. Default 2."""
    friction_window: float
    """Velocity window of the Coulomb-friction rows (rad/s). Default 0.2."""
    verbose: bool
    """One line per SQP iteration on stderr. Default False."""
    qp_solver: Literal["Structured", "Clarabel"]
    """QP solver of the SQP iterations. Default "Structured"."""

class PlanSettings(TypedDict, total=False):
    """Settings of the learned planner (`tomp_planner::PlanSettings`): `Planner.load(settings=...)`,
    `Planner.settings`."""

    torque_margin: float
    """Allowed torque violation: |tau| <= (1 + margin) tau_max. Default 0.05."""
    max_time_scaling: float
    """Largest time scaling (>= 1) before PlanningError. Default 3."""
    scaling_tolerance: float
    """Relative tolerance of the time-scaling search. Default 1e-3."""
    out_of_range_is_error: bool
    """An input outside the training range is an error, not a warning. Default False."""
    range_tolerance: float
    """Slack on the training range, fraction of each input's range. Default 0.01."""
    novelty: Literal["Off", "KernelProxy", "Variance"]
    """Novelty measurement. Default "KernelProxy"."""
    novelty_threshold: float
    """Novelty above this (in [0, 1]) is flagged. Default 0.5."""
    novelty_is_error: bool
    """High novelty is an error, not a warning. Default False."""
    end_position_tolerance: float
    """Largest |q(T) - q_goal| accepted (rad). Default 1e-4."""
    end_velocity_tolerance: float
    """Largest |qd(T)| accepted (rad/s). Default 1e-3."""
    max_limit_correction: float
    """Largest excursion beyond a position limit the planner corrects (rad). Default 0.2."""
    max_speed_correction: float
    """Largest relative velocity-limit overshoot removed by changing the weights. Default 0.5."""
    max_torque_correction: float
    """Largest relative torque excess first removed by changing the weights. Default 1."""
    single_precision_weights: bool
    """The GP mean reads f32 copies of its weights. Default True."""
    slowdown_ramp: float
    """Ramp duration of the local slow-down (s; 0 disables). Default 0.05."""
    time_scaling: Literal["Prolong", "ToLimit"]
    """What the time scaling aims for. Default "Prolong"."""
    target_utilization: float
    """With "ToLimit": the peak torque utilisation aimed at. Default 1."""
    min_time_scaling: float
    """With "ToLimit": the smallest time-scaling factor. Default 0.8."""
    fallback: Literal["optimal", "refuse", "warn"]
    """What happens to a query the model cannot be trusted with. Default "optimal"."""
    fallback_settings: OptimalSettings
    """Settings of the optimal planner the fallback runs."""
    still_tolerance: float
    """A joint whose start and goal differ by at most this stays exactly still (rad). Default 1e-9."""
    hold_still_joints: bool
    """Hold a joint whose start is its goal in a moving plan. Default True."""
    hold_still_tolerance: float
    """Start-goal difference up to which `hold_still_joints` holds a joint (rad). Default 1e-3."""
    check_rate_hz: float
    """Rate at which every plan is also checked between its samples (Hz; 0: samples only).
    Default 1000."""

class DmpFitSettings(TypedDict, total=False):
    """The fit of `Dmp.encode` (`tomp_dmp3::FitSettings`), DmpSettings' `fit`."""

    method: Literal["Pointwise", "Lwr", "Decoder"]
    """Fit method. Default "Decoder"."""
    ridge: float
    """Relative ridge. Default 1e-9."""
    weight_position: float
    """Weight of the position rows. Default 1."""
    weight_velocity: float
    """Weight of the velocity rows. Default 1."""
    weight_acceleration: float
    """Weight of the acceleration rows. Default 0.01."""
    exact_end_state: bool
    """Enforce the end state exactly. Default True."""
    minimax_iterations: int
    """Lawson reweighting iterations of the decoder fit. Default 0."""
    row_scale: Literal["Absolute", "Peak"]
    """Scaling of the decoder-fit rows. Default "Absolute"."""

class _Strength(TypedDict):
    strength: float

class DmpClusteredCentres(TypedDict):
    """Centres denser near both ends, strength in [0, 1) (0 is uniform)."""

    Clustered: _Strength

class _Decay(TypedDict):
    decay: float

class DmpExponentialPhase(TypedDict):
    """Phase x = exp(-decay s), decay > 0."""

    Exponential: _Decay

class DmpSettings(TypedDict, total=False):
    """Settings of the DMP3 codec (`tomp_dmp3::Settings`): `Dmp(settings)`, `encode`, `decode`,
    `Dmp.settings`, `Planner.dmp_settings`."""

    n_basis: int
    """Basis functions per joint, M (>= 2). Default 30."""
    p: float
    """Pole magnitude (> 0). Default 11."""
    phase: Literal["Linear"] | DmpExponentialPhase
    """Phase variant. Default "Linear"."""
    width: float
    """Width factor of the basis functions (> 0). Default 1."""
    centres: Literal["Uniform"] | DmpClusteredCentres
    """Placement of the basis centres. Default {"Clustered": {"strength": 0.3}}."""
    spatial_factor: bool
    """Multiply the forcing by g - y_init. Default False."""
    spatial_floor: float
    """Floor of |g - y_init| in the spatial factor (rad). Default 0.01."""
    phase_factor: bool
    """Multiply the forcing by the phase. Default False."""
    time_scale: Literal["Duration", "Seconds"]
    """Time scale of the gains. Default "Duration"."""
    rk4_steps: int
    """RK4 steps over the motion (>= M). Default 256."""
    fit: DmpFitSettings
    """Fit used by `encode`."""

class InputInfo(TypedDict):
    """One input of x = (q_start, q_goal, payload) in `Planner.info`."""

    name: str
    """`q_start[j]`, `q_goal[j]` or `payload`."""
    min: float
    max: float
    tolerance: float
    constant: bool
    length_scale: NotRequired[float]
    """Absent for a constant input."""

class ModelInfo(TypedDict):
    """`Planner.info`: the data of `tomp model info --json`."""

    writer: str
    format_version: int
    robot_name: str
    urdf_sha256: str
    scenario: str
    joint_names: list[str]
    training_queries: int
    inputs: list[InputInfo]
    payload_range: list[float]
    duration_range: list[float]
    torque_scale: float
    dt: float
    dmp_basis: int
    inducing_points: int
    components: NotRequired[int]
    """Principal components of the weights; absent for uncompressed weights."""

class PlanningError(RuntimeError):
    """A valid query for which the planner found no admissible trajectory (infeasible within
    the allowed time scaling, end state off, a decoded sample outside the joint limits, an
    unusable prediction). The message is the Rust planner's."""

class Payload:
    """A payload rigidly attached to the tip link: mass (kg), centre of mass in the tip-link
    frame (m) and rotational inertia about the centre of mass (kg·m², 3x3 symmetric PSD)."""

    mass: float
    """Mass (kg, >= 0)."""
    def __init__(
        self, mass: float, com: ArrayLike | None = None, inertia: ArrayLike | None = None
    ) -> None:
        """`com` defaults to the tip-link origin, `inertia` to zero (a point mass). Raises
        ValueError for an invalid payload."""
    @property
    def com(self) -> F64:
        """Centre of mass in the tip-link frame (m), shape (3,)."""
    @property
    def inertia(self) -> F64:
        """Rotational inertia about the centre of mass (kg·m²), shape (3, 3)."""

class Robot:
    """A serial-chain robot from URDF: limits, payload, friction and the rigid-body
    algorithms. Vectors are (nv,) float64 arrays; every algorithm also takes (K, nv) batches.
    One Robot is used by one thread at a time (use `copy()` for another thread)."""

    @staticmethod
    def from_urdf(
        path: str | PathLike[str], tip: str | None = None, base: str | None = None
    ) -> Robot:
        """Loads a URDF file; the chain runs from `base` (default: the root link) to `tip`
        (default: the unique leaf, `tool0` if present). FileNotFoundError / OSError if the
        file cannot be read, ValueError for invalid URDF."""
    @staticmethod
    def from_urdf_string(xml: str, tip: str | None = None, base: str | None = None) -> Robot:
        """The same from URDF text."""
    def copy(self) -> Robot:
        """An independent copy (model, payload, friction; a new workspace)."""
    def __copy__(self) -> Robot: ...
    @property
    def name(self) -> str:
        """Robot name from the URDF."""
    @property
    def nv(self) -> int:
        """Number of velocity degrees of freedom (joints on the chain)."""
    @property
    def nq(self) -> int:
        """Number of configuration variables."""
    @property
    def joint_names(self) -> list[str]:
        """Joint names along the chain."""
    @property
    def base_link(self) -> str:
        """Base link of the chain."""
    @property
    def tip_link(self) -> str:
        """Tip link of the chain (the payload frame)."""
    @property
    def lower(self) -> F64:
        """Lower position limits (rad), (nv,)."""
    @property
    def upper(self) -> F64:
        """Upper position limits (rad), (nv,)."""
    @property
    def velocity_limit(self) -> F64:
        """Velocity limits (rad/s), (nv,)."""
    @property
    def effort_limit(self) -> F64:
        """Torque limits (N·m), (nv,)."""
    @property
    def limits(self) -> dict[str, F64]:
        """lower, upper (rad), velocity (rad/s), effort (N·m), each (nv,)."""
    @property
    def viscous(self) -> F64:
        """Viscous friction coefficients (N·m·s/rad), (nv,)."""
    @property
    def coulomb(self) -> F64:
        """Coulomb friction torques (N·m), (nv,)."""
    @property
    def armature(self) -> F64:
        """Rotor armature (kg·m²), (nv,)."""
    @property
    def total_mass(self) -> float:
        """Total mass of the links (kg), payload excluded."""
    @property
    def friction(self) -> str:
        """"off", "exact" (the default) or "smooth(v)"."""
    def set_friction(self, kind: str, velocity_scale: float = 0.05) -> None:
        """kind "off", "exact" or "smooth" (Coulomb smoothed by tanh(qd / velocity_scale))."""
    def set_payload(
        self,
        mass: float | Payload,
        com: ArrayLike | None = None,
        inertia: ArrayLike | None = None,
    ) -> None:
        """Attaches a payload to the tip link (see Payload). ValueError if invalid."""
    @property
    def payload(self) -> Payload:
        """The current payload."""
    def rnea(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> F64:
        """Inverse dynamics: tau = M(q) qdd + C(q, qd) qd + g(q) + armature qdd + friction,
        payload included. (nv,) or (K, nv)."""
    def gravity(self, q: ArrayLike) -> F64:
        """g(q) = rnea(q, 0, 0) (N·m); (nv,) or (K, nv)."""
    def crba(self, q: ArrayLike) -> F64:
        """Joint-space inertia matrix M(q), (nv, nv); a (K, nv) batch gives (K, nv, nv)."""
    def aba(self, q: ArrayLike, qd: ArrayLike, tau: ArrayLike) -> F64:
        """Forward dynamics: qdd with rnea(q, qd, qdd) == tau. (nv,) or (K, nv)."""
    def forward_kinematics(self, q: ArrayLike) -> F64:
        """Tool pose in the base frame, 4x4 homogeneous; a (K, nv) batch gives (K, 4, 4)."""
    def jacobian(self, q: ArrayLike) -> F64:
        """Geometric Jacobian of the tool origin, rows [linear; angular], (6, nv) or (K, 6, nv)."""
    def ik(
        self,
        pose: ArrayLike,
        configuration: str | int | None = None,
        reference: ArrayLike | None = None,
        *,
        kind: IkKind = "opw",
        seed: ArrayLike | None = None,
        hold: Sequence[str] = (),
        position_tolerance: float = 1e-9,
    ) -> F64 | None:
        """Inverse kinematics of a 4x4 tool pose (base frame) with the solver a scenario's
        `[robot] ik` names.

        kind "opw" (analytic, ortho-parallel 6R arms with a spherical wrist) and "ur" (analytic,
        Universal-Robots-shaped 6R arms): the solution in `configuration` "shoulder-elbow-wrist"
        (front|back, up|down, noflip|flip; or an index 0..8; default "front-up-noflip"). With
        `reference`, the representation within limits nearest to it. None if out of reach in that
        configuration or outside the limits. ValueError for an arm without the solver's geometry.

        kind "numeric" (damped least squares, any chain): from `seed` ((nv,), required; no
        `configuration` or `reference`), iterates kept within the joint limits, the joints named
        in `hold` fixed at their seed value. The result when converged or both the position (m)
        and orientation (rad) errors are at most `position_tolerance`, else None.

        ValueError for a pose that is not a rigid transform or bad arguments."""

class OptimalResult:
    """The result of `tomp.optimal`: status and the trajectory sampled at `dt` with torques.
    An unsuccessful solve is a status, not an exception."""

    @property
    def status(self) -> str:
        """"solved", "max_iterations", "infeasible" or "numerical_error"."""
    @property
    def solved(self) -> bool:
        """status == "solved"."""
    @property
    def duration(self) -> float:
        """Duration of the motion (s)."""
    @property
    def message(self) -> str:
        """Why the solve did not end "solved" (empty otherwise)."""
    @property
    def iterations(self) -> int:
        """SQP iterations over all attempts."""
    @property
    def attempts(self) -> int:
        """Attempts made."""
    @property
    def solve_time(self) -> float:
        """Wall time of the solve (s)."""
    @property
    def constraint_violation(self) -> float:
        """Largest scaled constraint violation at the knots."""
    @property
    def peak_torque_utilization(self) -> float:
        """max |tau| / tau_max over the 1 kHz check."""
    @property
    def peak_velocity_utilization(self) -> float:
        """max |qd| / qd_max over the 1 kHz check."""
    @property
    def min_position_margin(self) -> float:
        """Smallest distance to a position limit (rad; negative if violated)."""
    @property
    def check_passed(self) -> bool:
        """Whether the 1 kHz limit check passed."""
    @property
    def settings(self) -> OptimalSettings:
        """The solver settings used."""
    @property
    def times(self) -> F64:
        """Sample times (s), (K,)."""
    @property
    def q(self) -> F64:
        """Positions (rad), (K, nv)."""
    @property
    def qd(self) -> F64:
        """Velocities (rad/s), (K, nv)."""
    @property
    def qdd(self) -> F64:
        """Accelerations (rad/s²), (K, nv)."""
    @property
    def jerk(self) -> F64:
        """Jerks (rad/s³), (K, nv)."""
    @property
    def tau(self) -> F64:
        """Inverse-dynamics torques (N·m), (K, nv)."""
    def at_time(self, t: float | ArrayLike) -> State:
        """Exact state (q, qd, qdd) at time t (clamped to [0, duration])."""

def optimal(
    robot: Robot,
    q_start: ArrayLike,
    q_goal: ArrayLike,
    payload: float | Payload | None = None,
    settings: OptimalSettings | None = None,
    dt: float = 0.004,
    preset: Literal["accurate", "fast"] = "accurate",
) -> OptimalResult:
    """The fastest rest-to-rest motion that keeps every torque within settings["torque_scale"]
    times the limits (tomp-optimal's SQP, the same problem as `tomp optimal`). `payload`: kg,
    a Payload, or None for the robot's current payload. `preset`: "accurate" (80 intervals, as
    `tomp optimal`) or "fast" (32, the runtime fallback's); `settings` overlay the preset's.
    Runs without the GIL. ValueError for bad input."""

class Trajectory:
    """A trajectory sampled in time, read-only, cached (K, dof) float64 arrays: a plan at the
    control rate (PlanOutput.trajectory, resample) or a decoded primitive (tomp.dmp3.decode;
    tomp.dmp3.DecodedTrajectory is this class). `tau`, `joint_names`, `resample` and
    `to_follow_joint_trajectory` are a plan's only: ValueError for a decoded primitive."""

    @property
    def dof(self) -> int:
        """Number of joints."""
    @property
    def dt(self) -> float:
        """Sample period (s): the control period, or the period a primitive was decoded at."""
    @property
    def joint_names(self) -> list[str]:
        """Joint names of the robot's URDF chain, base to tip (dof,)."""
    @property
    def duration(self) -> float:
        """Time of the last sample (s)."""
    @property
    def times(self) -> F64:
        """Sample times (s), (K,)."""
    @property
    def q(self) -> F64:
        """Positions (rad), (K, dof)."""
    @property
    def qd(self) -> F64:
        """Velocities (rad/s), (K, dof)."""
    @property
    def qdd(self) -> F64:
        """Accelerations (rad/s²), (K, dof)."""
    @property
    def jerk(self) -> F64:
        """Jerks (rad/s³), (K, dof)."""
    @property
    def tau(self) -> F64:
        """Joint torques by full RNEA for the requested payload (N·m), (K, dof)."""
    def at_time(self, t: float | ArrayLike) -> State:
        """State (q, qd, qdd) at time t by quintic Hermite interpolation of the samples."""
    def resample(self, rate_hz: float) -> Trajectory:
        """This trajectory at `rate_hz` (what `tomp plan --rate` writes): sample k at
        min(k / rate_hz, duration), torques recomputed with the plan's payload. Raises
        ValueError unless 0 < rate_hz <= 1e5."""
    def to_follow_joint_trajectory(self, with_effort: bool = False) -> dict[str, Any]:
        """The goal of a ROS 2 control_msgs/action/FollowJointTrajectory, structured as the
        YAML of `tomp plan --out traj.yaml`: {"trajectory": {"joint_names": [...], "points":
        [{"positions", "velocities", "accelerations", "effort": list[float],
        "time_from_start": {"sec": int, "nanosec": int}}, ...]}}, one point per sample, the
        last at rest; `effort` is the checked torque with `with_effort`, else empty."""
    def __len__(self) -> int: ...

class PlanOutput:
    """The result of `Planner.plan`: the trajectory and how it was obtained."""

    @property
    def trajectory(self) -> Trajectory:
        """The trajectory at the control rate, torques included."""
    @property
    def duration(self) -> float:
        """Final duration (s)."""
    @property
    def predicted_duration(self) -> float:
        """Duration predicted by the GP (s)."""
    @property
    def source(self) -> str:
        """What produced the trajectory: "learned", "optimal" (the fallback) or "at_rest"."""
    @property
    def fallback_reason(self) -> str | None:
        """Why the learned plan was not used (None unless source is "optimal")."""
    @property
    def time_scaling(self) -> float:
        """Uniform time-scaling factor applied (1: as predicted; > 1: prolonged)."""
    @property
    def local_slowdown(self) -> float:
        """Duration factor of the local slow-down (1: none)."""
    @property
    def slowdown_segments(self) -> list[tuple[float, float, float, float]]:
        """The local slow-down's (start, end, ramp, height) segments in normalised time."""
    @property
    def peak_torque_utilization(self) -> float:
        """max |tau_j| / tau_max_j (1 = at the limit)."""
    @property
    def peak_torque_joint(self) -> int:
        """Joint (0-based) of the peak torque utilisation."""
    @property
    def peak_velocity_utilization(self) -> float:
        """max |qd_j| / qd_max_j."""
    @property
    def end_position_error(self) -> float:
        """max |q(T) - q_goal| (rad)."""
    @property
    def end_velocity(self) -> float:
        """max |qd(T)| (rad/s)."""
    @property
    def limit_correction(self) -> float:
        """Largest joint-limit excursion corrected in the predicted path (rad)."""
    @property
    def speed_correction(self) -> float:
        """Largest relative velocity-limit overshoot removed by the weight correction."""
    @property
    def torque_correction(self) -> float:
        """Peak torque utilisation before the torque correction (0: it did not run)."""
    @property
    def novelty(self) -> float:
        """Novelty in [0, 1] (NaN when not measured)."""
    @property
    def duration_std(self) -> float | None:
        """Predictive standard deviation of the duration (s), novelty mode "Variance" only."""
    @property
    def warnings(self) -> list[str]:
        """"outside_training_range:q_goal[2]", "high_novelty", "duration_clamped"."""
    @property
    def calculation_duration(self) -> float:
        """Wall time of the plan inside Rust (µs)."""
    @property
    def work(self) -> dict[str, int]:
        """What the plan took: decodes, integrations, corrections, full_checks, splits,
        between_checks, dynamics_states."""
    @property
    def primitive(self) -> Primitive:
        """The DMP3 primitive the trajectory decodes."""

class Planner:
    """The learned planner of one model file. Immutable and thread-safe; `plan` and
    `plan_batch` release the GIL."""

    @staticmethod
    def load(path: str | PathLike[str], settings: PlanSettings | None = None) -> Planner:
        """Loads a model file. FileNotFoundError / OSError for a missing, truncated, corrupted
        or foreign file; ValueError for invalid settings."""
    def plan(
        self,
        q_start: ArrayLike,
        q_goal: ArrayLike,
        payload: float | Payload | None = None,
        qd_start: ArrayLike | None = None,
        qdd_start: ArrayLike | None = None,
    ) -> PlanOutput:
        """The learned time-optimal motion, torque-checked with the full dynamics. A moving start
        (`qd_start`, `qdd_start`; None: zero) is planned by the optimal planner (source
        "optimal", fallback_reason "moving start: ..."), its first sample that state. ValueError
        for bad input (a start velocity over its limit, a joint that cannot stop before its
        position limit among it); PlanningError when no admissible trajectory exists."""
    def plan_batch(
        self,
        queries: ArrayLike | Sequence[Query],
        return_exceptions: bool = False,
        threads: int | None = None,
    ) -> list[PlanOutput | Exception]:
        """Plans an (N, 2 dof + 1) array of rows (q_start, q_goal, payload), or a sequence of
        tuples / dicts, on all cores without the GIL; results in query order. A failing query
        raises ("query i: ...") unless `return_exceptions`, which puts the exception in its
        place."""
    def _rust_timings(
        self,
        q_start: ArrayLike,
        q_goal: ArrayLike,
        payload: float | Payload | None = None,
        n: int = 2000,
        mode: str = "plan",
    ) -> npt.NDArray[np.int64]:
        """Benchmark helper: ns per plan timed inside Rust ("plan", "plan_into", "pooled")."""
    def robot(self) -> Robot:
        """The robot the model was trained for (no payload)."""
    @property
    def dof(self) -> int:
        """Number of joints."""
    @property
    def dt(self) -> float:
        """Control period of the output (s)."""
    @property
    def robot_name(self) -> str:
        """Robot name from the model's URDF."""
    @property
    def scenario(self) -> str:
        """Scenario name of the training data."""
    @property
    def training_queries(self) -> int:
        """Number of training queries."""
    @property
    def payload_range(self) -> tuple[float, float]:
        """Trained payload masses (min, max), kg."""
    @property
    def duration_range(self) -> tuple[float, float]:
        """Ground-truth durations (min, max), s."""
    @property
    def torque_scale(self) -> float:
        """Torque-limit scale of the ground truth."""
    @property
    def input_min(self) -> F64:
        """Smallest training input per entry of (q_start, q_goal, payload)."""
    @property
    def input_max(self) -> F64:
        """Largest training input per entry of (q_start, q_goal, payload)."""
    @property
    def input_tolerance(self) -> F64:
        """How far outside its training range each input is still planned by the model (rad, kg)."""
    @property
    def fixed_inputs(self) -> list[bool]:
        """Inputs that do not vary in the training data: left out of the GP, checked against their
        training value with their tolerance."""
    @property
    def torque_limits(self) -> F64:
        """Torque limits the plans are checked against (N·m)."""
    @property
    def velocity_limits(self) -> F64:
        """Velocity limits the plans are checked against (rad/s)."""
    @property
    def info(self) -> ModelInfo:
        """What the model file was trained for: the data of `tomp model info --json` (robot,
        joint_names, inputs with their training range, tolerance, constant flag and length
        scale, payload_range, sizes); pairs are lists, as in the JSON."""
    @property
    def settings(self) -> PlanSettings:
        """The plan settings."""
    @property
    def dmp_settings(self) -> DmpSettings:
        """The model's DMP3 settings (for tomp.dmp3.Dmp)."""

class Dmp:
    """A DMP3 codec with fixed settings."""

    def __init__(self, settings: DmpSettings | None = None) -> None:
        """ValueError for unknown keys or invalid settings."""
    @property
    def settings(self) -> DmpSettings:
        """The settings."""
    @property
    def n_basis(self) -> int:
        """Basis functions per joint, M."""
    def encode(
        self,
        times: ArrayLike,
        q: ArrayLike,
        qd: ArrayLike | None = None,
        qdd: ArrayLike | None = None,
        jerk: ArrayLike | None = None,
    ) -> Primitive:
        """Fits the weights of a sampled rest-to-rest motion: times (K,), q (K, J)."""
    def decode(
        self, primitive: Primitive, dt: float = 0.004, tau: float = 1.0, tail: float = 0.0
    ) -> Trajectory:
        """Samples every dt of the motion slowed down by tau, then `tail` s of settling."""

class Primitive:
    """A DMP3 primitive: duration, y_init, goal (J,) and weights (J, M)."""

    def __init__(
        self, duration: float, y_init: ArrayLike, goal: ArrayLike, weights: ArrayLike
    ) -> None:
        """ValueError for inconsistent shapes, non-finite values or duration <= 0."""
    @staticmethod
    def from_output_vector(
        y: ArrayLike, y_init: ArrayLike, goal: ArrayLike, n_basis: int
    ) -> Primitive:
        """The inverse of output_vector()."""
    @property
    def duration(self) -> float:
        """Duration at tau = 1 (s)."""
    @property
    def y_init(self) -> F64:
        """Start configuration, (J,)."""
    @property
    def goal(self) -> F64:
        """Goal configuration, (J,)."""
    @property
    def weights(self) -> F64:
        """Weights, (J, M)."""
    @property
    def dof(self) -> int:
        """Number of joints J."""
    @property
    def n_joints(self) -> int:
        """Number of joints J: `dof` under its former name."""
    @property
    def n_basis(self) -> int:
        """Basis functions per joint M."""
    def output_vector(self) -> F64:
        """(w, T): the flat weights followed by the duration, (J M + 1,)."""

def encode(
    times: ArrayLike,
    q: ArrayLike,
    qd: ArrayLike | None = None,
    qdd: ArrayLike | None = None,
    jerk: ArrayLike | None = None,
    settings: DmpSettings | None = None,
) -> Primitive:
    """Dmp(settings).encode(...)."""

def decode(
    primitive: Primitive,
    dt: float = 0.004,
    tau: float = 1.0,
    tail: float = 0.0,
    settings: DmpSettings | None = None,
) -> Trajectory:
    """Dmp(settings).decode(...); pass the settings the primitive was encoded with."""

def main() -> NoReturn:
    """The `tomp` command line on `sys.argv` (the package's `tomp` console script; the same code
    as the crates/cli binary). Raises SystemExit with its exit status: 0 success, 1 a failed
    command, 2 an argument error, 101 a Rust panic. Runs without the GIL; Ctrl-C ends the
    process."""
