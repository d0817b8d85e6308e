"""Type stubs of armsim (the native module armsim._native and its Python side)."""

from os import PathLike
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

_Vector = Union[npt.NDArray[np.float64], Sequence[float]]

class ArmsimError(Exception):
    """An input armsim refuses, or a run that stopped; the message is the CLI's."""

class Camera:
    """The view: an orbit around the robot by default, a look-at from ``eye`` where given."""

    def __init__(
        self,
        *,
        azimuth: Optional[float] = None,
        elevation: Optional[float] = None,
        distance: Optional[float] = None,
        target: Optional[Sequence[float]] = None,
        eye: Optional[Sequence[float]] = None,
        fov: Optional[float] = None,
    ) -> None:
        """azimuth from +x towards +y [deg; 45], elevation [deg, -90 to 90; 25], distance eye to
        target [m; the whole robot in view], target [m; the robot's centre], eye a look-at camera's
        eye [m], fov the vertical field of view [deg; 40]."""

_Image = npt.NDArray[np.uint8]

class Robot:
    """A robot: its moving joints (the order of every vector) and its links."""

    @staticmethod
    def load(
        path: Union[str, PathLike[str]],
        package_paths: Optional[Mapping[str, Union[str, PathLike[str]]]] = None,
    ) -> "Robot":
        """A robot folder (robot.urdf or robot.toml) or a URDF; ``package_paths`` maps
        ``package://NAME`` to folders, searched before ``ROS_PACKAGE_PATH``."""
    @property
    def name(self) -> str: ...
    @property
    def dof(self) -> int:
        """The number of moving joints: the length of q."""
    @property
    def joints(self) -> List[Dict[str, Any]]:
        """name, kind, lower/upper [rad or m], velocity [rad/s or m/s], effort [N·m or N],
        parent_link, child_link."""
    @property
    def links(self) -> List[str]: ...
    @property
    def end_effector(self) -> str:
        """The default end effector: the last link of the longest chain."""
    def fk(self, q: _Vector, link: Optional[str] = None) -> npt.NDArray[np.float64]:
        """world_from_link, shape (4, 4) [m]; link defaults to the end effector."""
    def jacobian(self, q: _Vector, link: Optional[str] = None) -> npt.NDArray[np.float64]:
        """Shape (6, dof): rows 0-2 linear [m/s], rows 3-5 angular [rad/s], world axes."""
    def rnea(
        self, q: _Vector, qd: _Vector, qdd: _Vector, gravity: Optional[_Vector] = None
    ) -> npt.NDArray[np.float64]:
        """τ = M q̈ + C q̇ + g, shape (dof,) [N·m or N]; gravity [m/s²] defaults to (0, 0, -9.81)."""
    def gravity(self, q: _Vector, gravity: Optional[_Vector] = None) -> npt.NDArray[np.float64]:
        """g(q), shape (dof,) [N·m or N]."""
    def crba(self, q: _Vector) -> npt.NDArray[np.float64]:
        """M(q), shape (dof, dof) [kg·m² or kg], symmetric."""
    def aba(
        self, q: _Vector, qd: _Vector, tau: _Vector, gravity: Optional[_Vector] = None
    ) -> npt.NDArray[np.float64]:
        """q̈ = M⁻¹ (τ − C q̇ − g), shape (dof,) [rad/s² or m/s²]."""
    def snapshot(
        self,
        q: Optional[_Vector] = None,
        size: Tuple[int, int] = (640, 480),
        camera: Optional[Camera] = None,
        shadows: bool = True,
        grid: bool = True,
        headlight: bool = False,
        antialias: str = "auto",
    ) -> _Image:
        """The robot at q (default all 0) as (height, width, 3) uint8 sRGB, as ``armsim snapshot``
        draws it; antialias is auto, msaa, smooth or off; headlight puts the light at the eye, without
        shadows (MuJoCo's look: headlight=True, grid=False, antialias="msaa")."""

class Experiment:
    """An experiment spec, checked as ``armsim run`` checks it."""

    @staticmethod
    def from_toml(path_or_text: str) -> "Experiment":
        """A spec file's path, or TOML text."""
    @property
    def source(self) -> str: ...
    @property
    def modes(self) -> List[str]: ...
    @property
    def repetitions(self) -> int: ...
    @property
    def engine(self) -> str: ...
    def run(
        self,
        engine: Optional[str] = None,
        threads: Optional[int] = None,
        out: Optional[Union[str, PathLike[str]]] = None,
        progress: bool = True,
        force: bool = False,
    ) -> "Run":
        """Runs it as ``armsim run`` does (no video); Ctrl-C raises KeyboardInterrupt."""

class Run:
    """A finished run."""

    @property
    def summary(self) -> Dict[str, Any]:
        """summary.json as a dict."""
    @property
    def summary_json(self) -> str: ...
    @property
    def out(self) -> Optional["PathLike[str]"]:
        """The run folder (a pathlib.Path), where run() was given out."""
    @property
    def complete(self) -> bool: ...
    def samples(self, mode: str, repetition: int = -1) -> Dict[str, npt.NDArray[np.float64]]:
        """Column name (t_s, JOINT.q_rad, ...) -> float64 array of shape (rows,); repetition is
        1-based, negative from the last."""
    def snapshot(
        self,
        t: Optional[float] = None,
        mode: str = "nn_fuzzy",
        repetition: int = -1,
        size: Tuple[int, int] = (640, 480),
        camera: Optional[Camera] = None,
        ghost: bool = True,
        shadows: bool = True,
        grid: bool = True,
        headlight: bool = False,
        antialias: str = "auto",
    ) -> _Image:
        """The arm at t [s from the repetition's start; default its end], the reference arm
        translucent over it where ghost, as (height, width, 3) uint8."""
    def render(
        self,
        out: Union[str, PathLike[str]],
        mode: str = "nn_fuzzy",
        repetition: int = -1,
        fps: float = 30.0,
        size: Tuple[int, int] = (1280, 720),
        speed: float = 1.0,
        camera: Optional[Camera] = None,
        caption: bool = True,
        chart: bool = True,
        ghost: bool = True,
        trail: bool = True,
        shadows: bool = True,
        grid: bool = True,
        headlight: bool = False,
        antialias: str = "auto",
        encoder: str = "openh264",
        force: bool = False,
    ) -> Dict[str, Any]:
        """An MP4 of the repetition, as ``armsim render`` makes it: out, frames, bytes, render_s,
        wall_s. Ctrl-C raises KeyboardInterrupt and leaves no partial file."""

class JointCompensator:
    """One joint's PD and Eq. 12 (with the settling law and the bounds) and its T_m(k)."""

    name: str
    motor_torque: float
    @property
    def kp(self) -> float: ...
    @property
    def kd(self) -> float: ...
    @property
    def gear_ratio(self) -> float: ...
    @property
    def compensates(self) -> bool: ...
    @property
    def estimated_friction(self) -> float: ...
    @property
    def saturated(self) -> bool: ...
    def pd_torque(self, position_error: float, velocity_error: float) -> float:
        """Kp e + Kd ė [N·m], rotor side."""
    def estimate(self, torque_input: float, rotor_velocity: float) -> float:
        """NN(T_in, θ̇_r) [N·m]."""
    def next(
        self,
        control_torque: float,
        rotor_velocity: float,
        rotor_load: float,
        holding: bool,
        gain: float = 1.0,
    ) -> float:
        """T_m(k+1) [N·m] from T_c(k), θ̇_r(k), g/n and whether the reference holds."""

class FuzzyGain:
    """One joint's fuzzy gain in one sense (Tables I-II, Eqs. 9-11) behind the run's guards."""

    @property
    def gain(self) -> float: ...
    @property
    def status(self) -> str:
        """initial, adapting, in_dead_band, saturated, not_improving, at_bound, unsettled,
        hunting or approaching."""
    @property
    def rule(self) -> str:
        """"paper" (learns from settled windows only) or "evidence" (every window)."""
    @property
    def table(self) -> Tuple[List[float], List[float]]:
        """Breakpoints e1..e5 [deg] and factors w1..w5."""
    def factor(self, error_deg: float, move_sign: float) -> float: ...
    def update(
        self,
        error_deg: float,
        move_sign: float,
        settled: bool = True,
        saturated: bool = False,
        hunting: bool = False,
        swing_deg: float = 0.0,
    ) -> float:
        """One evaluation at the end of a hold from its e_ss [deg]; the new gain."""

class Sim:
    """The experiment's arm at home, stepped one control period at a time."""

    def __init__(
        self, experiment: Experiment, mode: str = "nn_fuzzy", engine: Optional[str] = None
    ) -> None: ...
    @staticmethod
    def from_robot(
        robot: Union[str, PathLike[str]],
        actuators: Optional[Union[str, PathLike[str]]] = None,
        mode: str = "nn_fuzzy",
        engine: Optional[str] = None,
        duration: float = 10.0,
        package_paths: Optional[Mapping[str, Union[str, PathLike[str]]]] = None,
    ) -> "Sim":
        """A robot folder or URDF with its drives, at home, holding still for duration [s]."""
    @property
    def joints(self) -> List[str]: ...
    @property
    def period(self) -> int: ...
    @property
    def control_period(self) -> float: ...
    @property
    def steps(self) -> int: ...
    @property
    def has_feedforward(self) -> bool: ...
    def reference(self, t: float) -> Dict[str, npt.NDArray[np.float64]]:
        """q_ref, qd_ref, qdd_ref (shape (dof,), rad, rad/s, rad/s²) at trajectory time t [s]
        (``observe()["t_trajectory"]``, the clock that extended holds stop)."""
    def observe(self) -> Dict[str, Any]:
        """t, t_trajectory, q, qd, q_ref, qd_ref, qdd_ref, gravity_torque, rotor_load, feedforward, holding,
        sense, rotor_angle, rotor_velocity, motor_torque, friction_branch, friction_torque,
        link_torque (arrays of shape (dof,), SI units)."""
    @property
    def q(self) -> npt.NDArray[np.float64]:
        """The link angles now [rad or m], shape (dof,)."""
    @property
    def qd(self) -> npt.NDArray[np.float64]:
        """The link velocities now [rad/s or m/s], shape (dof,)."""
    @property
    def readings(self) -> List[str]:
        """The rows of observe_into, in order (observe()'s keys; holding 1.0/0.0, sense ±1.0)."""
    def observe_into(self, out: npt.NDArray[np.float64]) -> float:
        """observe() written into out, float64 of shape (len(readings), dof), C-contiguous, kept
        by the caller (no arrays made); returns t [s]."""
    def step(self, motor_torques: _Vector, state: bool = True) -> Optional[Dict[str, Any]]:
        """Applies T_m [N·m] over one period; the state at its end (None with state=False)."""
    def step_builtin(
        self, gains: Optional[Sequence[Sequence[float]]] = None, state: bool = True
    ) -> Optional[Dict[str, Any]]:
        """One period of the built-in controller in the Sim's mode (None with state=False)."""
    def compensator(self, joint: Union[int, str]) -> JointCompensator: ...
    def fuzzy_gain(self) -> FuzzyGain:
        """A gain at 1 with the experiment's table, rule and hunting step."""

def identify(
    log_path: Union[str, PathLike[str]],
    method: str = "plateaus",
    drive: Optional[Union[str, PathLike[str]]] = None,
    stuck_velocity: Optional[float] = None,
    window: float = ...,
    out: Optional[Union[str, PathLike[str]]] = None,
    report: Optional[Union[str, PathLike[str]]] = None,
    force: bool = False,
) -> Dict[str, Any]:
    """``armsim identify LOG``: method "plateaus" or "dynamic" (needs drive; window [s]);
    stuck_velocity [rad/s]. With out, the identified actuator file is written (as the CLI writes
    it); with report, report.md and plots. Returns method, log, actuator_toml, actuator (a dict),
    out, pos/neg (dry [N·m], viscous [N·m·s/rad], quadratic [N·m·s²/rad²], se, rms [N·m], ...),
    and plateaus, velocity_limit [rad/s], stiction_torque [N·m] or window_s, min_speed."""

def synthesize_log(
    actuator: Union[str, PathLike[str]],
    out: Union[str, PathLike[str]],
    encoder_counts: int = 4096,
    torque_noise: float = 0.01,
    seed: int = 1,
    high_speed_levels: int = 0,
    force: bool = False,
) -> Dict[str, Any]:
    """``armsim identify --synthesize ACTUATOR --out OUT``: a plateau bench log of the drive; returns
    rows, duration_s [s], out."""

def samples_frame(run: Run, mode: str, repetition: int = -1) -> Any:
    """run.samples(...) as a pandas DataFrame indexed by t_s."""
