"""
hexapilot's C++ core: kinematics, reduced dynamics and the closed loop of a 6-RSU platform
"""
from __future__ import annotations
import collections.abc
import numpy
import numpy.typing
import typing
__all__: list[str] = ['Adaptation', 'CANAL', 'CHANNELS', 'COMMAND_PACKET_SIZE', 'ClassicalWashout', 'Controller', 'CueingPipeline', 'ENVELOPE_LIMITS', 'FAULT_CAUSES', 'FGNETFDM_SIZE', 'ForwardKinematicsError', 'HOST_PACKET_SIZE', 'LegMargins', 'Limits', 'MOTION_STATES', 'MPCStepper', 'MPCWashout', 'MotionComputer', 'MotionReplay', 'OTOLITH', 'PACKET_REASONS', 'POSE_AXES', 'ParameterError', 'Pilot', 'Platform', 'Preset', 'SingularConfigurationError', 'THRESHOLDS', 'Trajectory', 'WorkspaceError', 'adaptation_gene_bounds', 'canal_state_space', 'controller_names', 'cost_weights', 'crank_angles', 'cueing_metrics', 'decode_command_packet', 'estimate_count', 'gene_names', 'head_motion', 'leg_reach', 'loop_defaults', 'motion_settings_defaults', 'otolith_state_space', 'parse_fgnetfdm', 'parse_host_packet', 'payload_parameter_names', 'payload_parameters', 'payload_regressor', 'perceive', 'simd_info', 'trajectory', 'workspace_ranges']
class WorkspaceError(ValueError):
    """
    A pose outside the workspace: the message names the leg(s) and by how much the loop fails to close.
    """
class SingularConfigurationError(ValueError):
    """
    A configuration where A_vn or Bbar is (nearly) singular; .condition holds the condition number.
    """
class ForwardKinematicsError(ValueError):
    """
    Forward kinematics did not converge (or converged to another assembly mode).
    """
class ParameterError(ValueError):
    """
    A refused parameter set: the message says why; .parameter names the parameter at fault ("" where no single one is).
    """
class Limits:
    """
    A platform's operating limits (docs/mechanism.md, "Limits"), read-only: change them with
    ``platform.limits = {"torque_max": 3.0}`` (a mapping overlaid on the current limits, or another
    platform's ``Limits``), validated against the mechanism like every parameter.
    
    Attributes
    ----------
    crank_angle_min, crank_angle_max : float [rad]
        The crank angle beta_n's stops (+beta turns the crank tip down; the lower stop is the max).
    crank_rate_max : float [rad/s]
        Largest |beta_dot_n|.
    torque_max : float [N m]
        Largest |tau_n|.
    rod_angle_max : float [rad]
        Largest misalignment of either rod end from its direction at home_pose, measured in the body
        the joint is fixed to (the crank below, the platform above).
    park_margin : float [rad]
        The park pose has every crank this far above the lower stop.
    park_pose : ndarray (6,) [m, rad]
        Derived: forward kinematics with every beta_n = crank_angle_max - park_margin.
    """
    names: typing.ClassVar[list] = ['crank_angle_min', 'crank_angle_max', 'crank_rate_max', 'torque_max', 'rod_angle_max', 'park_margin']
    def __repr__(self) -> str:
        ...
    def to_dict(self) -> dict:
        """
        The settable limits as {name: float} (SI units), in the order of ``Limits.names``.
        """
    @property
    def crank_angle_max(self) -> float:
        ...
    @property
    def crank_angle_min(self) -> float:
        ...
    @property
    def crank_rate_max(self) -> float:
        ...
    @property
    def park_margin(self) -> float:
        ...
    @property
    def park_pose(self) -> numpy.ndarray:
        ...
    @property
    def rod_angle_max(self) -> float:
        ...
    @property
    def torque_max(self) -> float:
        ...
class LegMargins:
    """
    Each leg's use of its limits at one state (``Platform.leg_margins``): (6,) arrays over the legs
    of fractions of the limit, 0 at home at rest and 1 at the limit.
    
    Attributes
    ----------
    crank_angle : ndarray (6,)
        The share of the travel from the home crank angle to the stop on the side the crank moved to.
    crank_rate : ndarray (6,)
        |beta_dot| / crank_rate_max.
    rod_angle_crank, rod_angle_platform : ndarray (6,)
        The lower (crank) and upper (platform) rod end's misalignment / rod_angle_max.
    torque : ndarray (6,)
        |tau| / torque_max.
    worst : ndarray (6,)
        Per leg, the largest of the five.
    """
    def __repr__(self) -> str:
        ...
    @property
    def crank_angle(self) -> numpy.ndarray:
        ...
    @property
    def crank_rate(self) -> numpy.ndarray:
        ...
    @property
    def rod_angle_crank(self) -> numpy.ndarray:
        ...
    @property
    def rod_angle_platform(self) -> numpy.ndarray:
        ...
    @property
    def torque(self) -> numpy.ndarray:
        ...
    @property
    def worst(self) -> numpy.ndarray:
        ...
class Platform:
    """
    The 6-RSU platform: parameters, limits, kinematics and reduced Lagrangian dynamics.
    
    ``Platform()`` is the "prototype" preset; ``Platform.preset(name)`` makes any preset
    (docs/mechanism.md). A platform keeps its preset's name (``preset_name``) whatever parameter
    is changed, through copies, dicts and TOML: the preset's washout and controller defaults go
    with it. Every parameter is an attribute; assigning one validates the whole mechanism (with
    its limits) first and leaves the Platform unchanged if the new value is rejected
    (ParameterError, a ValueError naming the field). Array attributes are returned read-only:
    assign a whole new array to change them. Units are SI (m, kg, s, rad).
    """
    parameter_names: typing.ClassVar[list] = ['base_joints', 'crank_axis_angles', 'platform_joints', 'crank_length', 'crank_mass', 'crank_com', 'crank_inertia', 'rod_length', 'rod_mass', 'rod_com', 'rod_inertia', 'platform_mass', 'platform_com', 'platform_inertia', 'gravity', 'home_pose', 'condition_limit']
    preset_names: typing.ClassVar[list] = ['prototype', 'full_scale']
    @staticmethod
    def from_dict(values: typing.Any, base: typing.Any = None) -> Platform:
        """
        A Platform: ``base`` (default the preset ``values["preset"]`` names, else "prototype") with
        ``values`` overlaid.
        
        Parameters
        ----------
        values : Mapping[str, object]
            Parameter names (``Platform.parameter_names``) to values, SI units and shapes of the
            attributes; ``"preset"``: a preset's name (with ``base``, it must be base's);
            ``"limits"``: a mapping of limit names (``Limits.names``) to numbers. Coupled values
            (every length and the home height, say) are validated together.
        base : Platform, optional
            The parameters, limits and preset not in ``values``; it is not changed.
        
        Returns
        -------
        Platform
            A new Platform; the merged set is validated once, as a whole.
        
        Raises
        ------
        ParameterError
            (a ValueError) for an unknown name, a value of the wrong type or shape, or a set that
            cannot describe a working mechanism; ``.parameter`` names the one at fault.
        """
    @staticmethod
    def from_toml(path: typing.Any) -> Platform:
        """
        A Platform from a TOML file written by :meth:`to_toml` (or any subset of its keys): the
        preset its ``preset`` key names (default "prototype") with the file's ``[platform]`` table
        overlaid and validated as a whole, as :meth:`from_dict` without ``base``.
        
        Parameters
        ----------
        path : str or os.PathLike
        
        Returns
        -------
        Platform
        
        Raises
        ------
        ValueError
            When the file holds anything but one ``[platform]`` table; ParameterError (a ValueError)
            for an unknown or invalid parameter, as :meth:`from_dict`.
        """
    @staticmethod
    def preset(name: str) -> Platform:
        """
        A named platform (docs/mechanism.md, "Presets").
        
        Parameters
        ----------
        name : str
            One of ``Platform.preset_names``: ``"prototype"`` (the paper's reduced-scale mechanism,
            also ``Platform()``) or ``"full_scale"`` (a rotary 6-RSU sized to carry a cockpit and a
            pilot: every length x4, a 750 kg payload).
        
        Returns
        -------
        Platform
        
        Raises
        ------
        ParameterError
            (a ValueError) for an unknown name; the message names it and lists the known ones.
        """
    def __copy__(self) -> Platform:
        ...
    def __deepcopy__(self, arg0: dict) -> Platform:
        ...
    def __init__(self) -> None:
        """
        The "prototype" preset.
        """
    def __repr__(self) -> str:
        ...
    def condition_numbers(self, u: typing.Any) -> tuple[numpy.ndarray, float]:
        """
        (leg_conditions (6,), bbar_condition): Frobenius condition of each A_vn, and the 2-norm condition of Bbar with its angle rows scaled by the platform radius. Does not raise on singularity.
        """
    def constraint_jacobian(self, q: typing.Any) -> numpy.ndarray:
        """
        A = df/dq (18, 24), Eq. 18, analytic; columns in the order of q.
        """
    def copy(self) -> Platform:
        """
        An independent copy.
        """
    def crank_jacobian(self, u: typing.Any) -> numpy.ndarray:
        """
        J_beta = d beta / d u (6, 6) at pose u; Bbar is its transpose.
        """
    def dependent_rates(self, u: typing.Any, u_dot: typing.Any) -> numpy.ndarray:
        """
        V_dot = -A_v^-1 A_u u_dot (18,), Eq. 20: [beta_dot 1..6 | gamma_dot 1..6 | lambda_dot 1..6] [rad/s].
        """
    def energy(self, u: typing.Any, u_dot: typing.Any) -> tuple[float, float]:
        """
        (T, U) [J]: kinetic energy of all 13 bodies and potential g sum(m z_com), zero at Z = 0 (Eq. 26).
        """
    def forward_dynamics(self, u: typing.Any, u_dot: typing.Any, tau: typing.Any) -> numpy.ndarray:
        """
        Task acceleration u_ddot (6,) produced by crank torques tau (6,): Mbar^-1 (Bbar tau - hbar).
        """
    def forward_kinematics(self, beta: typing.Any, guess: typing.Any = None, max_iterations: typing.SupportsInt | typing.SupportsIndex = 50, tolerance: typing.SupportsFloat | typing.SupportsIndex = 1e-13) -> numpy.ndarray:
        """
        Forward kinematics: the pose u (6,) whose crank angles are beta (6,) [rad].
        
        Newton-Raphson on the 18 loop closures in (u, gamma, lambda) with Jacobian [A_u A_v2]
        (Eq. 19), warm-started at `guess` (default: the home pose). Raises ForwardKinematicsError
        when it does not converge to `tolerance` [m] in `max_iterations`, or lands on another branch.
        """
    def full_dynamics(self, q: typing.Any, q_dot: typing.Any) -> tuple[numpy.ndarray, numpy.ndarray, numpy.ndarray, numpy.ndarray]:
        """
        The unreduced model of Eq. 21 in all 24 coordinates: (M (24, 24), h (24,), B (24, 6),
        A_dot q_dot (18,)), so that M q_ddot + h = B tau + A^T rho. For checks and inspection.
        """
    def inverse_dynamics(self, u: typing.Any, u_dot: typing.Any, u_ddot: typing.Any) -> numpy.ndarray:
        """
        Crank torques tau (6,) [N m] that produce u_ddot at (u, u_dot): Bbar^-1 (Mbar u_ddot + hbar).
        """
    def inverse_kinematics(self, u: typing.Any) -> numpy.ndarray:
        """
        Closed-form inverse kinematics (Eqs. 10-17).
        
        Parameters: u (6,) pose [X, Y, Z (m), theta, phi, psi (rad)].
        Returns q (24,): [u | beta_1..6 | gamma_1..6 | lambda_1..6] (Eq. 9).
        Raises WorkspaceError naming the leg(s) that cannot close and by how much.
        """
    def leg_margins(self, u: typing.Any, tau: typing.Any, u_dot: typing.Any = None) -> LegMargins:
        """
        Each leg's use of its limits at pose u (6,) [m, rad] with crank torques tau (6,) [N m] and
        velocity u_dot (6,) [m/s, rad/s] (default at rest): a :class:`LegMargins` of fractions of
        ``limits`` (1 = at the limit). Raises WorkspaceError outside the workspace.
        """
    def loop_closure(self, q: typing.Any) -> numpy.ndarray:
        """
        f(q) (18,): the loop closures of Eq. 8, 3 per leg, zero on the manifold [m].
        """
    def reduced_dynamics(self, u: typing.Any, u_dot: typing.Any) -> tuple[numpy.ndarray, numpy.ndarray, numpy.ndarray]:
        """
        The reduced model Mbar u_ddot + hbar = Bbar tau (Eq. 24) at state (u, u_dot).
        
        Returns (Mbar (6, 6) symmetric positive definite, hbar (6,), Bbar (6, 6) = (d beta/d u)^T).
        Raises WorkspaceError outside the workspace, SingularConfigurationError (with .condition)
        where A_vn or Bbar is nearly singular (condition above `condition_limit`).
        """
    def to_dict(self) -> dict:
        """
        Everything as plain Python values, SI units: ``"preset"`` (its name), every parameter
        (float or nested list, in the order of ``Platform.parameter_names``), then ``"limits"``
        ({name: float}, ``Limits.names``). ``Platform.from_dict(p.to_dict())`` equals ``p``.
        """
    def to_toml(self, path: typing.Any) -> typing.Any:
        """
        Write the platform to a TOML file as one ``[platform]`` table (:meth:`to_dict`: its preset's
        name, every parameter and a ``[platform.limits]`` table; SI units).
        
        Parameters
        ----------
        path : str or os.PathLike
            The file to write (overwritten).
        
        Returns
        -------
        pathlib.Path
            ``path``.
        """
    def update(self, values: typing.Any) -> None:
        """
        Overlay ``values`` (a mapping of parameter names, as in :meth:`from_dict`) on this Platform.
        
        The merged set is validated once, as a whole; on ParameterError the Platform is unchanged.
        """
    @property
    def base_joints(self) -> numpy.ndarray:
        """
        (6, 3) base revolute joints b_n, inertial frame [m].
        """
    @base_joints.setter
    def base_joints(self, arg1: typing.Any) -> None:
        ...
    @property
    def condition_limit(self) -> float:
        """
        Condition number above which A_vn or scaled Bbar counts as singular.
        """
    @condition_limit.setter
    def condition_limit(self, arg1: typing.Any) -> None:
        ...
    @property
    def crank_axis_angles(self) -> numpy.ndarray:
        """
        (6,) alpha_n: polar angle of each crank's vertical swing plane (Eq. 11) [rad].
        """
    @crank_axis_angles.setter
    def crank_axis_angles(self, arg1: typing.Any) -> None:
        ...
    @property
    def crank_com(self) -> float:
        """
        Crank centre of mass, distance from its joint along the link [m].
        """
    @crank_com.setter
    def crank_com(self, arg1: typing.Any) -> None:
        ...
    @property
    def crank_inertia(self) -> numpy.ndarray:
        """
        (3,) crank principal inertia about its COM, link frame [kg m^2].
        """
    @crank_inertia.setter
    def crank_inertia(self, arg1: typing.Any) -> None:
        ...
    @property
    def crank_length(self) -> float:
        """
        l: crank (bottom link) length [m].
        """
    @crank_length.setter
    def crank_length(self, arg1: typing.Any) -> None:
        ...
    @property
    def crank_mass(self) -> float:
        """
        m: crank mass [kg].
        """
    @crank_mass.setter
    def crank_mass(self, arg1: typing.Any) -> None:
        ...
    @property
    def gravity(self) -> float:
        """
        g: gravity along -Z [m/s^2].
        """
    @gravity.setter
    def gravity(self, arg1: typing.Any) -> None:
        ...
    @property
    def home_pose(self) -> numpy.ndarray:
        """
        (6,) home pose u0 [m, rad].
        """
    @home_pose.setter
    def home_pose(self, arg1: typing.Any) -> None:
        ...
    @property
    def limits(self) -> Limits:
        """
        The operating limits (:class:`Limits`); assign a mapping of limit names or a Limits to change them.
        """
    @limits.setter
    def limits(self, arg1: typing.Any) -> None:
        ...
    @property
    def platform_com(self) -> numpy.ndarray:
        """
        (3,) platform centre of mass, body frame [m].
        """
    @platform_com.setter
    def platform_com(self, arg1: typing.Any) -> None:
        ...
    @property
    def platform_inertia(self) -> numpy.ndarray:
        """
        (3, 3) platform inertia about its COM, body frame (Eq. A6) [kg m^2].
        """
    @platform_inertia.setter
    def platform_inertia(self, arg1: typing.Any) -> None:
        ...
    @property
    def platform_joints(self) -> numpy.ndarray:
        """
        (6, 3) platform joints p_n, body frame [m].
        """
    @platform_joints.setter
    def platform_joints(self, arg1: typing.Any) -> None:
        ...
    @property
    def platform_mass(self) -> float:
        """
        m_p: platform mass [kg].
        """
    @platform_mass.setter
    def platform_mass(self, arg1: typing.Any) -> None:
        ...
    @property
    def preset_name(self) -> str:
        """
        The preset this platform was made from (kept when a parameter changes).
        """
    @property
    def radius(self) -> float:
        """
        Mean radius of the platform joints [m]: the length that turns angles into metres.
        """
    @property
    def rod_com(self) -> float:
        """
        Rod centre of mass, distance from the crank tip along the rod [m].
        """
    @rod_com.setter
    def rod_com(self, arg1: typing.Any) -> None:
        ...
    @property
    def rod_inertia(self) -> numpy.ndarray:
        """
        (3,) rod principal inertia about its COM, link frame [kg m^2].
        """
    @rod_inertia.setter
    def rod_inertia(self, arg1: typing.Any) -> None:
        ...
    @property
    def rod_length(self) -> float:
        """
        l': rod (upper link) length [m].
        """
    @rod_length.setter
    def rod_length(self, arg1: typing.Any) -> None:
        ...
    @property
    def rod_mass(self) -> float:
        """
        m': rod mass [kg].
        """
    @rod_mass.setter
    def rod_mass(self, arg1: typing.Any) -> None:
        ...
class Adaptation:
    """
    Parameters of a computed-torque law's augmentation for unknown payloads (docs/adaptive.md).
    Plain data with the core's defaults; validated when a Controller is built with it.
    """
    def __init__(self, kind: str = 'none') -> None:
        ...
    @property
    def compensation_limit(self) -> float:
        """
        Neuro-fuzzy: bound of each consequent [m/s^2 or rad/s^2].
        """
    @compensation_limit.setter
    def compensation_limit(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def error_range(self) -> numpy.ndarray:
        """
        Neuro-fuzzy: membership centres span [-range, range] of e per axis [m, rad], (6,).
        """
    @error_range.setter
    def error_range(self, arg1: typing.Any) -> None:
        ...
    @property
    def gamma(self) -> numpy.ndarray:
        """
        Neuro-fuzzy: adaptation rate per axis [1/s^2], (6,).
        """
    @gamma.setter
    def gamma(self, arg1: typing.Any) -> None:
        ...
    @property
    def inertia_floor(self) -> float:
        """
        Adaptive: smallest eigenvalue of the inertia estimate [kg m^2].
        """
    @inertia_floor.setter
    def inertia_floor(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def ki(self) -> numpy.ndarray:
        """
        Integral: K_i per axis [1/s^3], (6,).
        """
    @ki.setter
    def ki(self, arg1: typing.Any) -> None:
        ...
    @property
    def kind(self) -> str:
        """
        'none', 'integral', 'adaptive' or 'neuro_fuzzy'.
        """
    @kind.setter
    def kind(self, arg1: str) -> None:
        ...
    @property
    def lambda_(self) -> numpy.ndarray:
        """
        Neuro-fuzzy: s = e_dot + lambda e per axis [1/s], (6,).
        """
    @lambda_.setter
    def lambda_(self, arg1: typing.Any) -> None:
        ...
    @property
    def mass_max(self) -> float:
        """
        Adaptive: upper bound of the mass estimate [kg].
        """
    @mass_max.setter
    def mass_max(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def mass_min(self) -> float:
        """
        Adaptive: lower bound of the mass estimate [kg].
        """
    @mass_min.setter
    def mass_min(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def memberships(self) -> int:
        """
        Neuro-fuzzy: Gaussian sets per input (2..7).
        """
    @memberships.setter
    def memberships(self, arg0: typing.SupportsInt | typing.SupportsIndex) -> None:
        ...
    @property
    def payload_radius(self) -> float:
        """
        Adaptive: the payload lies within this distance of the body origin [m] (bounds m c and I).
        """
    @payload_radius.setter
    def payload_radius(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def rate_first_moment(self) -> float:
        """
        Adaptive: P for m c [kg s^2].
        """
    @rate_first_moment.setter
    def rate_first_moment(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def rate_inertia(self) -> float:
        """
        Adaptive: P for I's diagonal [kg m^2 s^2] (off-diagonal entries: half).
        """
    @rate_inertia.setter
    def rate_inertia(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def rate_mass(self) -> float:
        """
        Adaptive: P for the mass [kg s^2/m^2].
        """
    @rate_mass.setter
    def rate_mass(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def rate_range(self) -> numpy.ndarray:
        """
        Neuro-fuzzy: the same for e_dot per axis [m/s, rad/s], (6,).
        """
    @rate_range.setter
    def rate_range(self, arg1: typing.Any) -> None:
        ...
    @property
    def width(self) -> float:
        """
        Neuro-fuzzy: membership standard deviation / centre spacing.
        """
    @width.setter
    def width(self, arg0: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class Pilot:
    """
    The pilot block H_e(s) = exp(-T s) / (t_lag s + 1) (Eq. 44) between the real error and the
    error the controller sees. delay = T [s] (a whole number of steps of the run's dt), lag = t_lag [s].
    Defaults T = 0.2 s, t_lag = 0.1 s (docs/mechanism.md). See docs/pilot.md for the discretisation.
    """
    def __init__(self, delay: typing.SupportsFloat | typing.SupportsIndex = 0.2, lag: typing.SupportsFloat | typing.SupportsIndex = 0.1) -> None:
        ...
    def __repr__(self) -> str:
        ...
    @property
    def delay(self) -> float:
        """
        T: transport delay [s].
        """
    @property
    def lag(self) -> float:
        """
        t_lag: first-order lag constant [s].
        """
class Trajectory:
    """
    A desired motion u_d(t) with analytic derivatives.
    """
    @staticmethod
    def _piecewise_cubic(breaks: collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex], coefficients: collections.abc.Sequence[typing.SupportsFloat | typing.SupportsIndex]) -> Trajectory:
        ...
    def __repr__(self) -> str:
        ...
    def evaluate(self, t: typing.Any) -> typing.Any:
        """
        (u_d, u_d_dot, u_d_ddot) at time(s) t: (6,) each for a scalar, (n, 6) for an array.
        """
    @property
    def amplitude(self) -> float:
        """
        [m or rad]
        """
    @property
    def default_t_span(self) -> float:
        """
        4 s for the paths and the twist, 2 s for the step [s].
        """
    @property
    def frequency(self) -> float:
        """
        [rad/s]
        """
    @property
    def home(self) -> numpy.ndarray:
        """
        The pose the motion is about.
        """
    @property
    def name(self) -> str:
        ...
class Controller:
    """
    A computed-torque controller (CTC or NCT) with its own model.
    """
    @typing.overload
    def __init__(self, model: Platform, kind: str, kv: typing.Any, kp: typing.Any, alpha1: typing.SupportsFloat | typing.SupportsIndex = 1.0, alpha2: typing.SupportsFloat | typing.SupportsIndex = 1.0, delta1: typing.SupportsFloat | typing.SupportsIndex = 1.0, delta2: typing.SupportsFloat | typing.SupportsIndex = 1.0) -> None:
        ...
    @typing.overload
    def __init__(self, model: Platform, kind: str, kv: typing.Any, kp: typing.Any, alpha1: typing.SupportsFloat | typing.SupportsIndex, alpha2: typing.SupportsFloat | typing.SupportsIndex, delta1: typing.SupportsFloat | typing.SupportsIndex, delta2: typing.SupportsFloat | typing.SupportsIndex, adaptation: Adaptation) -> None:
        """
        With an augmentation for unknown payloads (docs/adaptive.md).
        """
    def torque(self, u: typing.Any, u_dot: typing.Any, u_d: typing.Any, u_d_dot: typing.Any, u_d_ddot: typing.Any) -> numpy.ndarray:
        """
        One evaluation of the law (Eq. 27 or 32): crank torques (6,) [N m] at the measured state, with no pilot.
        """
    @property
    def adaptation(self) -> Adaptation:
        """
        A copy of the augmentation's parameters (kind 'none' for CTC and NCT).
        """
    @property
    def alpha1(self) -> float:
        ...
    @property
    def alpha2(self) -> float:
        ...
    @property
    def delta1(self) -> float:
        ...
    @property
    def delta2(self) -> float:
        ...
    @property
    def genes(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        The gains in gene order (docs/mechanism.md): (12,) for CTC, (16,) for NCT, then an augmentation's genes.
        """
    @property
    def kind(self) -> str:
        ...
    @property
    def kp(self) -> numpy.ndarray:
        ...
    @property
    def kv(self) -> numpy.ndarray:
        ...
    @property
    def model(self) -> Platform:
        """
        A copy of the controller's model.
        """
class ClassicalWashout:
    """
    The classical washout's parameters (Reid and Nahon), validated; see docs/cueing.md.
    
    Every parameter is a keyword argument and an attribute; per-axis ones are (3,) arrays over
    (x, y, z) for the translational channel and (roll, pitch, yaw) for the rotational one, in the
    pilot's frame (x forward, y left, z up). A bad value raises ValueError naming the field, e.g.
    "washout.hp_frequency_x must be > 0 rad/s, got -1".
    
    Parameters
    ----------
    force_scale : (3,) [-], >= 0
        Gain on the specific force's deviation from trim, f - g e_z.
    force_limit : (3,) [m/s^2], > 0
        Limit of the scaled deviation.
    hp_frequency, hp_damping : (3,) [rad/s], [-], > 0
        w_n and zeta of the translational second-order high-pass s^2 / (s^2 + 2 zeta w_n s + w_n^2).
    hp_break : (3,) [rad/s], > 0
        w_b of the first-order high-pass s / (s + w_b) that makes the channel third order.
    tilt_frequency, tilt_damping : float [rad/s], [-], > 0
        The tilt-coordination low-pass w^2 / (s^2 + 2 zeta w s + w^2) of f_x, f_y.
    tilt_limit : float [rad], in (0, pi/2)
        Largest tilt.
    tilt_rate_limit : float [rad/s], > 0
        Largest tilt rate (keep it below the roll and pitch thresholds, about 2 deg/s).
    tilt_servo_time : float [s], > 0 and >= dt
        Time constant 1/k_r of the critically damped servo that follows the tilt target.
    rate_scale : (3,) [-], >= 0; rate_limit : (3,) [rad/s], > 0
        Gain and limit on the angular velocity (roll, pitch, yaw).
    rot_frequency, rot_damping : (3,) [rad/s], [-], > 0
        The rotational second-order high-pass of the Euler-angle rates.
    """
    bounds: typing.ClassVar[numpy.ndarray]
    parameter_names: typing.ClassVar[list] = ['force_scale_x', 'force_scale_y', 'force_scale_z', 'force_limit_x', 'force_limit_y', 'force_limit_z', 'hp_frequency_x', 'hp_frequency_y', 'hp_frequency_z', 'hp_damping_x', 'hp_damping_y', 'hp_damping_z', 'hp_break_x', 'hp_break_y', 'hp_break_z', 'tilt_frequency', 'tilt_damping', 'tilt_limit', 'tilt_rate_limit', 'tilt_servo_time', 'rate_scale_roll', 'rate_scale_pitch', 'rate_scale_yaw', 'rate_limit_roll', 'rate_limit_pitch', 'rate_limit_yaw', 'rot_frequency_roll', 'rot_frequency_pitch', 'rot_frequency_yaw', 'rot_damping_roll', 'rot_damping_pitch', 'rot_damping_yaw']
    @staticmethod
    def from_vector(vector: typing.Any) -> ClassicalWashout:
        """
        ClassicalWashout from a flat (32,) vector in parameter_names order.
        """
    def __copy__(self) -> ClassicalWashout:
        ...
    def __deepcopy__(self, arg0: dict) -> ClassicalWashout:
        ...
    def __getstate__(self) -> tuple[list[float]]:
        ...
    def __init__(self, **kwargs) -> None:
        """
        ClassicalWashout(**parameters): defaults for anything not given.
        """
    def __repr__(self) -> str:
        ...
    def __setstate__(self, arg0: tuple) -> None:
        ...
    def copy(self) -> ClassicalWashout:
        ...
    def to_vector(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        The parameters as a flat (32,) vector in parameter_names order.
        """
    @property
    def force_limit(self) -> numpy.ndarray:
        ...
    @force_limit.setter
    def force_limit(self, arg1: typing.Any) -> None:
        ...
    @property
    def force_scale(self) -> numpy.ndarray:
        ...
    @force_scale.setter
    def force_scale(self, arg1: typing.Any) -> None:
        ...
    @property
    def hp_break(self) -> numpy.ndarray:
        ...
    @hp_break.setter
    def hp_break(self, arg1: typing.Any) -> None:
        ...
    @property
    def hp_damping(self) -> numpy.ndarray:
        ...
    @hp_damping.setter
    def hp_damping(self, arg1: typing.Any) -> None:
        ...
    @property
    def hp_frequency(self) -> numpy.ndarray:
        ...
    @hp_frequency.setter
    def hp_frequency(self, arg1: typing.Any) -> None:
        ...
    @property
    def rate_limit(self) -> numpy.ndarray:
        ...
    @rate_limit.setter
    def rate_limit(self, arg1: typing.Any) -> None:
        ...
    @property
    def rate_scale(self) -> numpy.ndarray:
        ...
    @rate_scale.setter
    def rate_scale(self, arg1: typing.Any) -> None:
        ...
    @property
    def rot_damping(self) -> numpy.ndarray:
        ...
    @rot_damping.setter
    def rot_damping(self, arg1: typing.Any) -> None:
        ...
    @property
    def rot_frequency(self) -> numpy.ndarray:
        ...
    @rot_frequency.setter
    def rot_frequency(self, arg1: typing.Any) -> None:
        ...
    @property
    def tilt_damping(self) -> float:
        ...
    @tilt_damping.setter
    def tilt_damping(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def tilt_frequency(self) -> float:
        ...
    @tilt_frequency.setter
    def tilt_frequency(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def tilt_limit(self) -> float:
        ...
    @tilt_limit.setter
    def tilt_limit(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def tilt_rate_limit(self) -> float:
        ...
    @tilt_rate_limit.setter
    def tilt_rate_limit(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
    @property
    def tilt_servo_time(self) -> float:
        ...
    @tilt_servo_time.setter
    def tilt_servo_time(self, arg1: typing.SupportsFloat | typing.SupportsIndex) -> None:
        ...
class MPCWashout:
    """
    The model-predictive washout's parameters, validated (mpc.hpp; docs/cueing.md, "Model-predictive
    cueing"). Pass it to ``cue(motion, washout=MPCWashout(), platform=...)``.
    
    Every parameter is a keyword argument and an attribute; the weights are (6,) arrays (a number sets
    all six) over the perceived channels (x, y, z, roll, pitch, yaw) for ``perceived_weight`` and over
    the pose axes (X, Y, Z, theta, phi, psi) for the others. A bad value raises ParameterError naming
    the field, e.g. "mpc.jerk_weight_x must be >= 0, got -1". The defaults work on both presets.
    
    Parameters
    ----------
    control_period : float [s], > 0
        One QP per control period; a whole multiple of the loop's dt. Default 0.01 (100 Hz).
    prediction_step : float [s], >= control_period
        The prediction's step after the first (which is one control period). Default 0.1.
    horizon_steps : int, >= 1
        Steps of ``prediction_step``: the horizon is control_period + horizon_steps prediction_step.
        Default 15 (1.51 s).
    block_steps : int, >= 1
        Move blocking: the inputs after the first block are held over this many steps. Default 1.
    perceived_weight : (6,) [-], >= 0, some > 0
        Weight of the perceived error per channel, in thresholds squared per second. Default 1.
    position_weight : (6,) [-], >= 0
        Return to neutral: (u - home) over the axis's pure-axis range, squared per second.
        Default 3, 3, 3, 0.3, 0.3, 1 (the tilt angles lightly: they give sustained forces).
    velocity_weight : (6,) [-], >= 0
        The pose rate over the range (per second), squared per second. Default 0.1.
    acceleration_weight : (6,) [-], >= 0
        The commanded acceleration over the force threshold (X, Y, Z) or the rotation threshold per
        second (angles), squared per second. Default 0.01.
    jerk_weight : (6,) [-], >= 0
        The change of acceleration between input blocks (and from the last applied one) in the same
        units, squared. Default 0.01.
    acceleration_limit : (6,) [m/s^2, rad/s^2], > 0
        Largest commanded acceleration per pose axis (inf for none): what the actuators are asked
        for, and a bound on the speed between the nodes where the workspace is checked.
        Default 5, 5, 5 m/s^2 and 3, 3, 3 rad/s^2.
    workspace_constraints : bool
        Constrain every leg's reach ratio (the real workspace, linearised about the last plan; soft
        with an exact penalty, so that the QP is always feasible); False is an unbounded workspace.
        Default True.
    workspace_margin : float [-], in (0, 1)
        The legs' reach ratio stays within +-(1 - margin) (1 is the workspace's edge). Default 0.05.
    tilt_rate_limit : float [rad/s], > 0
        A pitch or roll rate the aircraft does not have stays below this. Default the classical washout's, 2 deg/s.
    lookahead : bool
        False: the aircraft's current sample held over the horizon (what a real-time computer knows).
        True: the recorded future (an upper bound for recorded runs). Default False.
    max_iterations : int, >= 1
        ProxQP's outer iterations (of at most 50 inner ones each). Default 100.
    tolerance : float [-], > 0
        ProxQP's absolute tolerance. Default 1e-6.
    fallback_frequency : float [rad/s], > 0
        The critically damped decay to neutral commanded after a solver failure or an infeasible
        start. Default 1.
    """
    fields: typing.ClassVar[list] = ['control_period', 'prediction_step', 'horizon_steps', 'block_steps', 'perceived_weight', 'position_weight', 'velocity_weight', 'acceleration_weight', 'jerk_weight', 'acceleration_limit', 'workspace_constraints', 'workspace_margin', 'tilt_rate_limit', 'lookahead', 'max_iterations', 'tolerance', 'fallback_frequency']
    parameter_names: typing.ClassVar[list] = ['control_period', 'prediction_step', 'horizon_steps', 'block_steps', 'perceived_weight_x', 'perceived_weight_y', 'perceived_weight_z', 'perceived_weight_roll', 'perceived_weight_pitch', 'perceived_weight_yaw', 'position_weight_x', 'position_weight_y', 'position_weight_z', 'position_weight_theta', 'position_weight_phi', 'position_weight_psi', 'velocity_weight_x', 'velocity_weight_y', 'velocity_weight_z', 'velocity_weight_theta', 'velocity_weight_phi', 'velocity_weight_psi', 'acceleration_weight_x', 'acceleration_weight_y', 'acceleration_weight_z', 'acceleration_weight_theta', 'acceleration_weight_phi', 'acceleration_weight_psi', 'jerk_weight_x', 'jerk_weight_y', 'jerk_weight_z', 'jerk_weight_theta', 'jerk_weight_phi', 'jerk_weight_psi', 'acceleration_limit_x', 'acceleration_limit_y', 'acceleration_limit_z', 'acceleration_limit_theta', 'acceleration_limit_phi', 'acceleration_limit_psi', 'workspace_constraints', 'workspace_margin', 'tilt_rate_limit', 'lookahead', 'max_iterations', 'tolerance', 'fallback_frequency']
    acceleration_limit: typing.Any
    acceleration_weight: typing.Any
    block_steps: typing.Any
    control_period: typing.Any
    fallback_frequency: typing.Any
    horizon_steps: typing.Any
    jerk_weight: typing.Any
    lookahead: typing.Any
    max_iterations: typing.Any
    perceived_weight: typing.Any
    position_weight: typing.Any
    prediction_step: typing.Any
    tilt_rate_limit: typing.Any
    tolerance: typing.Any
    velocity_weight: typing.Any
    workspace_constraints: typing.Any
    workspace_margin: typing.Any
    @staticmethod
    def from_vector(vector: typing.Any) -> MPCWashout:
        """
        MPCWashout from a flat vector in parameter_names order.
        """
    def __copy__(self) -> MPCWashout:
        ...
    def __deepcopy__(self, arg0: dict) -> MPCWashout:
        ...
    def __getstate__(self) -> dict:
        ...
    def __init__(self, **kwargs) -> None:
        """
        MPCWashout(**parameters): defaults for anything not given; the set is validated once.
        """
    def __repr__(self) -> str:
        ...
    def __setstate__(self, arg0: dict) -> None:
        ...
    def copy(self) -> MPCWashout:
        ...
    def to_dict(self) -> dict:
        """
        The parameters as plain numbers and lists, by name (MPCWashout(**d) rebuilds it).
        """
    def to_vector(self) -> numpy.typing.NDArray[numpy.float64]:
        """
        The parameters as a flat vector in parameter_names order.
        """
    @property
    def size(self) -> dict:
        """
        The QP this set makes: steps, blocks, variables, constraints (rows), horizon [s].
        """
class MPCStepper:
    """
    The model-predictive washout stepped one sample at a time (mpc.hpp's MpcWashout).
    
    Parameters
    ----------
    mpc : MPCWashout
        The parameters.
    platform : Platform
        The platform: its workspace (the legs' reach), ranges and gravity.
    dt : float [s]
        The sample period of ``step``; ``mpc.control_period`` must be a whole multiple of it.
    head : (3,) [m]
        The head point in the platform's frame.
    """
    def __init__(self, mpc: MPCWashout, platform: Platform, dt: typing.SupportsFloat | typing.SupportsIndex, head: typing.Any) -> None:
        ...
    def last_qp(self) -> dict:
        """
        The last QP: minimise 1/2 z^T H z + g^T z subject to l <= C z <= u and lb <= z <= ub, and ProxQP's z (the block accelerations, then the legs' slacks).
        """
    def plan(self) -> tuple[numpy.ndarray, numpy.ndarray, numpy.ndarray]:
        """
        The last plan: node times (N + 1,) [s] from its solve, pose and rate (N + 1, 6) at the nodes.
        """
    def reset(self, force: typing.Any, rate: typing.Any) -> None:
        """
        Reset to the aircraft's trim: force (3,) [m/s^2] and rate (3,) [rad/s], pilot's frame.
        """
    def step(self, force: typing.Any, rate: typing.Any, future_force: typing.Any = None, future_rate: typing.Any = None) -> tuple[numpy.ndarray, numpy.ndarray, numpy.ndarray, str]:
        """
        One sample: (u, u_dot, u_ddot, status), the reference at t_k and the acceleration held over the sample; future_force, future_rate (M, 3) from this sample on are used when mpc.lookahead.
        """
    @property
    def counters(self) -> dict:
        """
        solves, solver_failures, infeasible_starts, iterations, last_iterations, last_solve_time, max_solve_time [s].
        """
    @property
    def ranges(self) -> numpy.ndarray:
        """
        r_i of the cost: the smaller side of each pure-axis range (6,) [m, rad].
        """
    @property
    def size(self) -> dict:
        """
        The QP's size (MPCWashout.size).
        """
class Preset:
    """
    A preset's record (docs/mechanism.md, "Presets"): the defaults that go with a named platform.
    ``Preset(platform.preset_name)`` looks them up; ``Platform.preset(name)`` makes the platform.
    
    Parameters
    ----------
    name : str
        One of ``Platform.preset_names``.
    
    Attributes
    ----------
    name : str
    washout : ClassicalWashout
        The washout's defaults for this platform (a copy; docs/cueing.md, "Defaults per platform").
    controller : str
        The kind of the cueing's controller, "ctc" or "nct".
    controller_genes : ndarray (12,) or (16,)
        Its gains as genes (``hexapilot.gene_names(controller)``); the controller's model is the plant.
    
    Raises
    ------
    ParameterError
        For an unknown name (``.parameter`` is "preset").
    """
    def __init__(self, name: str) -> None:
        ...
    def __repr__(self) -> str:
        ...
    @property
    def controller(self) -> str:
        ...
    @property
    def controller_genes(self) -> numpy.ndarray:
        ...
    @property
    def name(self) -> str:
        ...
    @property
    def washout(self) -> ClassicalWashout:
        ...
class MotionComputer:
    """
    The motion computer's loop thread (C++): MotionComputer(platform, controller, washout, listen, *,
    send="", out="", duration=0, realtime=True, priority=80, head=(0, 0, 0.25), actuator=None,
    washout_fault=None, settings_json="", platform_name="", **settings). ``washout``: a ClassicalWashout,
    or an MPCWashout (its solves on a thread of their own; session.json's washout.solver).
    ``actuator`` (a dict: delay [s], bandwidth [Hz], fail_after) runs the simulated drive instead of the
    simulated mechanism. ``washout_fault`` (a dict: kind "failed" or "nonfinite", at, count, every_reset)
    makes the washout fail on cue (a test double: docs/online.md, "Washout failures"). ``settings`` are
    motion_settings_defaults()'s keys.
    """
    def __init__(self, platform: Platform, controller: Controller, washout: typing.Any, listen: str, *, send: str = '', out: str = '', duration: typing.SupportsFloat | typing.SupportsIndex = 0.0, realtime: bool = True, priority: typing.SupportsInt | typing.SupportsIndex = 80, head: typing.Any = None, actuator: typing.Any = None, washout_fault: typing.Any = None, settings_json: str = '', platform_name: str = '', **kwargs) -> None:
        ...
    def latest(self) -> typing.Any:
        """
        The newest command the recorder has drained (a dict, decode_command's fields), None before the first.
        """
    def request(self, command: str) -> None:
        """
        engage, park or reset, taken at the next tick.
        """
    def start(self) -> None:
        ...
    def stop(self) -> None:
        ...
    def summary(self) -> str:
        """
        session.json's content, now.
        """
    def wait(self, timeout: typing.SupportsFloat | typing.SupportsIndex) -> bool:
        """
        Wait up to timeout seconds for the loop to end; True if it ended.
        """
    @property
    def host_age(self) -> float:
        ...
    @property
    def port(self) -> int:
        ...
    @property
    def rate(self) -> float:
        ...
    @property
    def running(self) -> bool:
        ...
    @property
    def state(self) -> str:
        ...
    @property
    def ticks(self) -> int:
        ...
class MotionReplay:
    """
    The motion computer's tick stepped by hand (no clock, no socket), for replaying a recorded session:
    MotionReplay(platform, controller, washout, *, head=None, actuator=None, washout_fault=None, **settings)
    as MotionComputer;
    receive(data) per datagram of a tick, then tick(missed) -> the command packet (bytes).
    """
    def __init__(self, platform: Platform, controller: Controller, washout: typing.Any, *, head: typing.Any = None, actuator: typing.Any = None, washout_fault: typing.Any = None, **kwargs) -> None:
        ...
    def receive(self, data: bytes) -> str:
        ...
    def request(self, command: str) -> None:
        ...
    def tick(self, missed: bool = False) -> bytes:
        ...
class CueingPipeline:
    """
    The cueing pipeline one sample at a time (pipeline.hpp): the washout (ClassicalWashout, or MPCWashout),
    its reference, the closed loop (or a measured platform), head motion, otolith and canal filters, the metrics.
    
    CueingPipeline(platform, controller, washout, dt, head=None, hold=True, torque_limit=None,
    ranges=None, source="simulated"). reset(force, rate) to the first sample (trim); push(force, rate)
    each next sample, returning the samples completed (a list of dicts; the washout answers sample k
    when it receives sample k + 1, so a push completes the sample `latency` before it); finish() at the
    end. With source="measured", push_measured(force, rate, u, u_dot, u_ddot) or push_cranks(force,
    rate, beta, beta_dot) give the platform's state at the sample the push completes. run(force, rate)
    is reset, every push and finish over (N, 3) series in one call (GIL released).
    """
    @typing.overload
    def __init__(self, platform: Platform, controller: Controller, washout: ClassicalWashout, dt: typing.SupportsFloat | typing.SupportsIndex, head: typing.Any = None, hold: bool = True, torque_limit: typing.Any = None, ranges: typing.Any = None, source: str = 'simulated') -> None:
        ...
    @typing.overload
    def __init__(self, platform: Platform, controller: Controller, washout: MPCWashout, dt: typing.SupportsFloat | typing.SupportsIndex, head: typing.Any = None, hold: bool = True, torque_limit: typing.Any = None, ranges: typing.Any = None, source: str = 'simulated') -> None:
        """
        The same with the model-predictive washout (MPCWashout, mpc.hpp) as the pipeline's washout:
        its QP solved every control period; with lookahead, run() hands it the recorded future.
        """
    def finish(self) -> list:
        """
        No more samples (simulated platform): the samples completed.
        """
    def finish_cranks(self, beta: typing.Any, beta_dot: typing.Any) -> list:
        """
        No more samples, with the measured crank angles at the last.
        """
    def finish_measured(self, u: typing.Any, u_dot: typing.Any, u_ddot: typing.Any) -> list:
        """
        No more samples, with the measured state at the last.
        """
    def push(self, specific_force: typing.Any, angular_velocity: typing.Any) -> list:
        """
        The next aircraft sample (simulated platform): the samples completed, as dicts.
        """
    def push_cranks(self, specific_force: typing.Any, angular_velocity: typing.Any, beta: typing.Any, beta_dot: typing.Any) -> list:
        """
        The next aircraft sample with the measured crank angles and rates [rad, rad/s] at the sample it completes.
        """
    def push_measured(self, specific_force: typing.Any, angular_velocity: typing.Any, u: typing.Any, u_dot: typing.Any, u_ddot: typing.Any) -> list:
        """
        The next aircraft sample with the measured platform state at the sample it completes.
        """
    def reset(self, specific_force: typing.Any, angular_velocity: typing.Any) -> None:
        """
        Start a run at the first sample (trim): the filters in steady state, the platform at rest at u_d(0).
        """
    def run(self, specific_force: typing.Any, angular_velocity: typing.Any) -> dict:
        """
        reset, push and finish over (N, 3) series in one call (GIL released): a dict of every series, the
        status, failure_time, failed_axis (index or None), message and metrics.
        """
    @property
    def ended(self) -> bool:
        """
        The run finished or failed.
        """
    @property
    def failed_axis(self) -> typing.Any:
        """
        The pose axis that ran out (POSE_AXES), or None while ok.
        """
    @property
    def failure_time(self) -> float:
        ...
    @property
    def latency(self) -> int:
        """
        Pushes between a sample and its output: 1, or 2 (simulated, hold=False).
        """
    @property
    def message(self) -> str:
        ...
    @property
    def metrics(self) -> dict:
        """
        The metrics of the samples output so far (a dict; cost inf after a failure).
        """
    @property
    def mpc_counters(self) -> typing.Any:
        """
        The model-predictive washout's solve counters (a dict; None for the classical washout).
        """
    @property
    def pushed(self) -> int:
        """
        Samples accepted since reset.
        """
    @property
    def ranges(self) -> numpy.ndarray:
        ...
    @property
    def samples(self) -> int:
        """
        Samples output since reset.
        """
    @property
    def status(self) -> str:
        """
        'ok', or why the platform could not follow: 'workspace', 'singular', 'diverged', 'error_bound'.
        """
def _cueing_batch(plant: Platform, model: Platform, controller: Controller, washout_rows: typing.Any, controller_rows: typing.Any, motions: list, dt: typing.SupportsFloat | typing.SupportsIndex, head: typing.Any = None, hold: bool = True, torque_limit: typing.Any = None, ranges: typing.Any = None, threads: typing.SupportsInt | typing.SupportsIndex = 0, lanes: typing.SupportsInt | typing.SupportsIndex = -1) -> dict:
    """
    The cueing cost of every washout row (N, 32) (and controller row (N, G), or None for the controller's
    gains) on every motion (a list of (force, rate) (n_j, 3) pairs at dt): a dict of cost (N, M) (inf for a
    failed run or a refused row), status (N lists of M str) and refused (N,). C++ threads, GIL released.
    """
def _head_motion_sample(u: typing.Any, u_dot: typing.Any, u_ddot: typing.Any, head: typing.Any, gravity: typing.SupportsFloat | typing.SupportsIndex) -> tuple[numpy.ndarray, numpy.ndarray]:
    """
    The C++ head motion of one sample (mpc.hpp): (specific force (3,), angular velocity (3,)), pilot's frame.
    """
def _mpc_washout(mpc: MPCWashout, platform: Platform, dt: typing.SupportsFloat | typing.SupportsIndex, specific_force: typing.Any, angular_velocity: typing.Any, head: typing.Any) -> dict:
    """
    Run the MPC washout over samples at t_k = k dt (pilot's frame, (N, 3) each): a dict of the reference Trajectory (kind 'sampled'), u, u_dot, u_ddot (N, 6), tilt_target (N, 2), per solve solve_times [s], statuses and iterations, and the counters.
    """
def _sampled_trajectory(dt: typing.SupportsFloat | typing.SupportsIndex, u: typing.Any, u_dot: typing.Any, u_ddot: typing.Any) -> Trajectory:
    """
    A Trajectory of kind 'sampled' (held acceleration between samples t_k = k dt).
    """
def _simulate(plant: Platform, controller: Controller, trajectory: Trajectory, t_span: typing.Any, dt: typing.Any, pilot: typing.Any, start: typing.Any, hold: bool, torque_limit: typing.Any, error_bound: typing.Any, weights: typing.Any, max_series_bytes: typing.Any = None) -> dict:
    ...
def _simulate_batch(plant: Platform, model: Platform, kind: str, trajectory: Trajectory, genes: typing.Any, t_span: typing.Any, dt: typing.Any, pilot: typing.Any, start: typing.Any, hold: bool, threads: typing.SupportsInt | typing.SupportsIndex, torque_limit: typing.Any, error_bound: typing.Any, weights: typing.Any, adaptation: typing.Any = None, lanes: typing.SupportsInt | typing.SupportsIndex = -1) -> dict:
    ...
def _washout(washout: ClassicalWashout, home: typing.Any, gravity: typing.SupportsFloat | typing.SupportsIndex, dt: typing.SupportsFloat | typing.SupportsIndex, specific_force: typing.Any, angular_velocity: typing.Any) -> dict:
    """
    Run the washout over samples at t_k = k dt (pilot's frame, (N, 3) each): a dict of the reference Trajectory (kind 'sampled'), u, u_dot, u_ddot (N, 6), force_scaled (N, 3), tilt_target, tilt, tilt_rate (N, 2) as (pitch theta, roll phi).
    """
def adaptation_gene_bounds(name: str) -> list[tuple[float, float]]:
    """
    (low, high) of each augmentation gene of controller `name`, after the outer loop's genes.
    """
def canal_state_space(axis: typing.SupportsInt | typing.SupportsIndex) -> tuple:
    """
    The canal model T_L T_a s^2 / ((1 + T_L s)(1 + T_S s)(1 + T_a s)) of axis 0 (roll), 1 (pitch) or 2 (yaw) as (A (3, 3), B (3, 1), C (1, 3), D) (vestibular.hpp).
    """
def controller_names() -> list[str]:
    """
    Names of every controller the core builds, in order: 'ctc', 'nct', then the augmented ones (docs/adaptive.md).
    """
def cost_weights(platform: Platform) -> numpy.ndarray:
    """
    The weights w_n of Eq. 39: [1, 1, 1, r, r, r] with r the platform radius [m].
    """
def crank_angles(platform: Platform, u: typing.Any) -> tuple[numpy.ndarray, numpy.ndarray]:
    """
    The crank angles beta (6,) [rad] at pose u and their gradient d beta / d u (6, 6) (mpc.hpp); ValueError where a leg cannot close.
    """
def cueing_metrics(dt: typing.SupportsFloat | typing.SupportsIndex, perceived_aircraft: typing.Any, perceived_platform: typing.Any, u: typing.Any, home: typing.Any, ranges: typing.Any, tau: typing.Any, ok: bool) -> dict:
    """
    The metrics of a run (cueing.hpp's CueingScore) over (N, 6) series at step dt: a dict of rms_error,
    false_cue_time, correlation, workspace_used, peak_torque (6,), duration, cost, samples.
    """
def decode_command_packet(data: bytes) -> typing.Any:
    """
    The C++ decoder of a command packet (a dict), or None for a wrong size, magic or version.
    """
def estimate_count(name: str) -> int:
    """
    Columns of SimulationResult.estimates for controller `name`.
    """
def gene_names(kind: str) -> list[str]:
    """
    Names of the genes of 'ctc' (12), 'nct' (16) or an augmented controller (docs/adaptive.md), in order.
    """
def head_motion(u: typing.Any, u_dot: typing.Any, u_ddot: typing.Any, head: typing.Any, gravity: typing.SupportsFloat | typing.SupportsIndex) -> tuple[numpy.typing.NDArray[numpy.float64], numpy.typing.NDArray[numpy.float64]]:
    """
    Specific force and angular velocity at the head, pilot's frame: (N, 3) each (cueing.hpp's HeadMotion).
    """
def leg_reach(platform: Platform, u: typing.Any) -> tuple[numpy.ndarray, numpy.ndarray]:
    """
    Each leg's reach ratio kappa (6,) at pose u and its gradient d kappa / d u (6, 6): the leg closes iff |kappa| <= 1 (mpc.hpp).
    """
def loop_defaults() -> dict:
    """
    The closed loop's defaults (LoopSettings): t_span [s], dt [s], hold, error_bound [m], max_series_bytes.
    """
def motion_settings_defaults() -> dict:
    """
    The motion computer's default settings, by the keyword names MotionComputer takes.
    """
def otolith_state_space() -> tuple:
    """
    The otolith model K (1 + tau_a s) / ((1 + tau_L s)(1 + tau_S s)) as (A (2, 2), B (2, 1), C (1, 2), D): x' = A x + B f, perceived = C x + D f (vestibular.hpp).
    """
def parse_fgnetfdm(data: bytes) -> tuple:
    """
    Parse a FlightGear native FDM packet (v24) into an MDA sample at the pilot's head (pilot's frame, SI): (reason, sample dict or None).
    """
def parse_host_packet(data: bytes) -> tuple:
    """
    Parse a hexapilot input packet: (reason, sample dict or None); reason 'ok' or why it was refused.
    """
def payload_parameter_names() -> list[str]:
    ...
def payload_parameters(platform: Platform) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, 1]"]:
    """
    theta (10,): [m, m c_x, m c_y, m c_z, I_xx, I_xy, I_xz, I_yy, I_yz, I_zz], body frame, inertia about the body origin [kg, kg m, kg m^2].
    """
def payload_regressor(platform: Platform, u: typing.Any, u_dot: typing.Any, a: typing.Any) -> typing.Annotated[numpy.typing.NDArray[numpy.float64], "[m, n]"]:
    """
    Y (6, 10) with M_p a + h_p = Y theta: the platform's share of Mbar a + hbar (docs/adaptive.md).
    """
def perceive(dt: typing.SupportsFloat | typing.SupportsIndex, specific_force: typing.Any, angular_velocity: typing.Any) -> tuple[numpy.typing.NDArray[numpy.float64], numpy.typing.NDArray[numpy.float64]]:
    """
    The otolith and canal models on (N, 3) series at step dt, from steady state for the first sample
    (vestibular.hpp's Perception): (perceived_force, perceived_rate), (N, 3) each.
    """
def simd_info() -> dict:
    """
    Which SIMD path simulate_batch takes on this CPU: lane_width (8, 4 or 2) and lane_isa
    ('avx512f', 'avx2+fma', 'sse2') of the default lanes, every lane width this CPU runs
    (lane_widths; pass one as lanes= to _simulate_batch, or 0 for the scalar loop), and the
    instruction set the rest of the core was built for (build_isa; 'sse2' for a portable build).
    """
def trajectory(name: str, amplitude: typing.Any = None, frequency: typing.Any = None, home: typing.Any = None) -> Trajectory:
    """
    A scenario of docs/mechanism.md: "path1" (z = z0 + 0.1 sin(pi t)), "path2" (x = 0.01 - 0.01 cos(pi t),
    y = 0.01 sin(pi t)), "path3" (theta = pi/36 sin(pi t), phi = pi/36 sin(2 pi t)), "step" (z + 0.05 at
    t = 0) or "twist" (psi = 0.2 sin(pi t)), about `home` (default u0). amplitude [m or rad] and
    frequency [rad/s] override the scenario's.
    """
def workspace_ranges(platform: Platform, tolerance: typing.SupportsFloat | typing.SupportsIndex = 0.0001) -> numpy.ndarray:
    """
    Pure-axis ranges about home, (6, 2) [lower < 0, upper > 0] per pose axis [m, rad]: bisection on
    inverse kinematics along each axis of u alone, up to 1 m or 1 rad, to `tolerance`.
    """
CANAL: dict = {'T_L': (6.1, 5.3, 10.2), 'T_S': 0.1, 'T_a': 30.0}
CHANNELS: tuple = ('x', 'y', 'z', 'roll', 'pitch', 'yaw')
COMMAND_PACKET_SIZE: int = 608
ENVELOPE_LIMITS: tuple = ('none', 'workspace', 'crank_angle', 'crank_rate', 'rod_angle', 'torque')
FAULT_CAUSES: tuple = ('none', 'envelope', 'overrun', 'adapter', 'diverged')
FGNETFDM_SIZE: int = 408
HOST_PACKET_SIZE: int = 120
MOTION_STATES: tuple = ('settled', 'engaging', 'engaged', 'parking', 'fault')
OTOLITH: dict = {'K': 0.4, 'tau_a': 13.2, 'tau_L': 5.33, 'tau_S': 0.66}
PACKET_REASONS: tuple = ('ok', 'size', 'magic', 'version', 'mode', 'nonfinite', 'range', 'sequence', 'duplicate', 'flood')
POSE_AXES: tuple = ('x (surge)', 'y (sway)', 'z (heave)', 'theta (pitch)', 'phi (roll)', 'psi (yaw)')
THRESHOLDS: tuple = (0.063, 0.057, 0.154, 0.03560471674068432, 0.03612831551628262, 0.026179938779914945)
__version__: str
