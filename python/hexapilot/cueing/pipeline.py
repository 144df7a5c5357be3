"""The cueing pipeline stepped one sample at a time from Python (docs/cueing.md, "The pipeline").

:class:`Pipeline` wraps the C++ pipeline (cpp/include/hexapilot/pipeline.hpp) that
:func:`hexapilot.cueing.cue` runs over a whole recorded motion: the classical washout, its sampled
reference, the closed loop (or the state of a real platform, measured), the motion at the head,
the otolith and canal models and the metrics. Pushing the samples one at a time gives exactly
what one call over the series gives.

The washout answers sample k when it receives sample k + 1 (its rotational channel takes the
rate's derivative over [t_k, t_k+1) from the next sample), so a push completes the sample before
it: one sample of latency, dt in real time (two with ``hold=False``, whose loop also reads the
next reference at the end of the step). :meth:`Pipeline.finish` completes what waits.
"""

from __future__ import annotations

import numpy as np

from hexapilot import _core
from hexapilot.cueing import chain
from hexapilot.cueing.chain import (
    _of_type,
    check_step,
    check_washout,
    default_controller,
    default_washout,
)
from hexapilot.cueing.head import DEFAULT_HEAD
from hexapilot.cueing.metrics import CueingMetrics
from hexapilot.simulation import LOOP_DEFAULTS

SOURCES = ("simulated", "measured")
"""Where the platform's motion comes from: the closed loop on the model, or measured."""


class Pipeline:
    """The cueing pipeline, one sample at a time.

    Parameters
    ----------
    platform : Platform, optional
        The plant (and the default controller's model); default ``Platform()`` (the prototype
        preset). The pipeline runs on a copy.
    washout : ClassicalWashout or MPCWashout, optional
        Default :func:`hexapilot.cueing.default_washout` of the platform; a copy is used.
    controller : CTC or NCT, optional
        Default :func:`hexapilot.cueing.default_controller`.
    dt : float
        The step of the washout, the loop and the filters [s].
    head : array_like (3,), optional
        The head point in the platform's frame [m]; default
        :data:`~hexapilot.cueing.head.DEFAULT_HEAD`.
    hold : bool
        Controller sampled and held per step (True) or evaluated at every RK4 stage.
    torque_limit : float or (6,), optional
        Saturate crank torques [N m].
    ranges : ndarray (6, 2), optional
        Pure-axis workspace ranges (default :func:`hexapilot.cueing.workspace_ranges`).
    source : {"simulated", "measured"}
        "simulated": the closed loop on the platform, from rest at the washout's first pose.
        "measured": the platform's state is given at every push (:meth:`push_measured`,
        :meth:`push_cranks`); the pipeline commands it (the controller's torque) and scores it.

    Examples
    --------
    >>> p = Pipeline(dt=1e-3)                       # doctest: +SKIP
    >>> p.reset(f[0], w[0])                         # trim
    >>> for k in range(1, len(f)):
    ...     for s in p.push(f[k], w[k]):           # sample k - 1 comes out
    ...         print(s["k"], s["u"], s["perceived_platform_force"])
    >>> p.finish(); p.metrics.cost
    """

    def __init__(
        self,
        platform=None,
        washout=None,
        controller=None,
        dt: float = LOOP_DEFAULTS["dt"],
        head=None,
        hold: bool = LOOP_DEFAULTS["hold"],
        torque_limit=None,
        ranges=None,
        source: str = "simulated",
    ) -> None:
        if source not in SOURCES:
            raise ValueError(f"source must be one of {SOURCES}, got {source!r}")
        self.dt = check_step(dt)
        # Copies, as cue() takes: the core copies them again when it is made, and no run reads
        # the caller's objects, which another thread may change meanwhile.
        self.platform = (
            _core.Platform() if platform is None else _of_type(platform, _core.Platform).copy()
        )
        self.washout = default_washout(self.platform) if washout is None else check_washout(washout)
        self.controller = (
            default_controller(self.platform)
            if controller is None
            else _of_type(controller, _core.Controller, "controller")
        )
        self.head = np.array(DEFAULT_HEAD if head is None else head, dtype=float)
        self.source = source
        self._core = _core.CueingPipeline(
            self.platform,
            self.controller,
            self.washout,
            self.dt,
            self.head,
            hold,
            torque_limit,
            None if ranges is None else np.asarray(ranges, dtype=float),
            source,
        )

    def reset(self, specific_force, angular_velocity) -> None:
        """Start a run at the first sample (trim): the filters in steady state for it and, when
        simulated, the platform at rest at the washout's first pose.

        Parameters
        ----------
        specific_force : array_like (3,)
            The aircraft's specific force at the head, pilot's frame [m/s^2].
        angular_velocity : array_like (3,)
            Its angular velocity (roll, pitch, yaw) [rad/s].

        Raises
        ------
        ValueError
            A non-finite entry; WorkspaceError when the first pose is outside the workspace.
        """
        self._core.reset(specific_force, angular_velocity)

    def push(self, specific_force, angular_velocity) -> list[dict]:
        """The next aircraft sample (simulated platform).

        Parameters
        ----------
        specific_force : array_like (3,)
            The aircraft's specific force at the head, pilot's frame [m/s^2].
        angular_velocity : array_like (3,)
            Its angular velocity (roll, pitch, yaw) [rad/s].

        Returns
        -------
        list of dict
            The samples completed (none, one, or none more once the run failed), each with
            ``k``, ``t`` [s], ``aircraft_force``, ``aircraft_rate`` (3,), ``u_d``, ``u_d_dot``,
            ``u_d_ddot`` (6,), ``force_scaled`` (3,), ``tilt``, ``tilt_rate``, ``tilt_target``
            (2,), ``u``, ``u_dot``, ``u_ddot``, ``tau`` (6,), ``platform_force``,
            ``platform_rate`` and the four ``perceived_*`` (3,), in the units of
            :class:`hexapilot.cueing.CueingResult`.

        Raises
        ------
        ValueError
            A non-finite entry (refused, naming the sample; the state is unchanged), a push
            before :meth:`reset` or after the run ended.
        """
        return self._core.push(specific_force, angular_velocity)

    def push_measured(self, specific_force, angular_velocity, u, u_dot, u_ddot) -> list[dict]:
        """The next aircraft sample with the platform's measured state at the sample the push
        completes (``source="measured"``).

        Parameters
        ----------
        specific_force, angular_velocity : array_like (3,)
            The aircraft sample, as in :meth:`push`.
        u, u_dot, u_ddot : array_like (6,)
            The platform's pose, rate and acceleration [m, rad, /s, /s^2].

        Returns
        -------
        list of dict
            As :meth:`push`; ``tau`` is the controller's torque command at the measured state.
        """
        return self._core.push_measured(specific_force, angular_velocity, u, u_dot, u_ddot)

    def push_cranks(self, specific_force, angular_velocity, beta, beta_dot) -> list[dict]:
        """The next aircraft sample with the measured crank angles and rates at the sample the
        push completes (``source="measured"``): the pose by forward kinematics, the rate through
        the crank Jacobian, the acceleration as the backward difference of the rates.

        Parameters
        ----------
        specific_force, angular_velocity : array_like (3,)
            The aircraft sample, as in :meth:`push`.
        beta, beta_dot : array_like (6,)
            Crank angles [rad] and rates [rad/s].

        Returns
        -------
        list of dict
            As :meth:`push_measured`.
        """
        return self._core.push_cranks(specific_force, angular_velocity, beta, beta_dot)

    def finish(self, u=None, u_dot=None, u_ddot=None, beta=None, beta_dot=None) -> list[dict]:
        """No more samples: completes what waits.

        Parameters
        ----------
        u, u_dot, u_ddot : array_like (6,), optional
            The measured state at the last sample (``source="measured"``), or
        beta, beta_dot : array_like (6,), optional
            its crank angles and rates.

        Returns
        -------
        list of dict
            The samples completed, as :meth:`push`.
        """
        if self.source == "simulated":
            return self._core.finish()
        if beta is not None:
            return self._core.finish_cranks(beta, beta_dot)
        return self._core.finish_measured(u, u_dot, u_ddot)

    def run(self, specific_force, angular_velocity) -> dict:
        """reset, every push and finish over whole series in one call (C++, GIL released).

        Parameters
        ----------
        specific_force, angular_velocity : array_like (N, 3)
            The aircraft's motion at t_k = k dt.

        Returns
        -------
        dict
            Every series of :class:`hexapilot.cueing.CueingResult` (one row per sample output),
            ``status``, ``failure_time``, ``failed_axis`` (an index of ``POSE_AXES`` or None),
            ``message`` and ``metrics`` (a dict).

        Raises
        ------
        ValueError
            More than :data:`hexapilot.cueing.chain.MAX_CHAIN_SAMPLES` rows (the series of the
            run would not fit the memory bound of :func:`hexapilot.cueing.cue`), refused before
            anything is computed.
        """
        shape = np.shape(specific_force)
        if len(shape) >= 1 and shape[0] > chain.MAX_CHAIN_SAMPLES:
            raise ValueError(
                f"{shape[0]:,} samples: at most {chain.MAX_CHAIN_SAMPLES:,} in one run (2 GiB "
                f"through the cueing chain); push them one at a time or split the motion"
            )
        return self._core.run(specific_force, angular_velocity)

    @property
    def latency(self) -> int:
        """Pushes between a sample and its output: 1, or 2 when simulated with ``hold=False``."""
        return self._core.latency

    @property
    def status(self) -> str:
        """ "ok", or why the platform could not follow ("workspace", "singular", ...)."""
        return self._core.status

    @property
    def failed_axis(self) -> str | None:
        """The pose axis that ran out, or None while the run is ok."""
        return self._core.failed_axis

    @property
    def message(self) -> str:
        """Why the run failed (empty while ok): status, time, the axis and its shares."""
        return self._core.message

    @property
    def ended(self) -> bool:
        """Whether the run finished or failed."""
        return self._core.ended

    @property
    def samples(self) -> int:
        """Samples output since :meth:`reset`."""
        return self._core.samples

    @property
    def metrics(self) -> CueingMetrics:
        """The metrics of the samples output so far (cost inf once the run failed)."""
        return CueingMetrics.from_core(self._core.metrics)

    @property
    def mpc_counters(self) -> dict | None:
        """The model-predictive washout's solve counters so far (solves, solver_failures,
        infeasible_starts, iterations, max_solve_time [s], ...); None for the classical washout."""
        return self._core.mpc_counters

    @property
    def ranges(self) -> np.ndarray:
        """The pure-axis workspace ranges the metrics use, (6, 2)."""
        return self._core.ranges
