"""Bug-like online planner for the articulated vehicle (thesis chapter 2.5 = Paper D section 3).

:class:`BugPlanner` turns the vehicle state, its speed and the sensed scan points into a
smooth path over a short horizon (for the coordinate converter and the MPC to follow) and a
mode: ``driving``, ``avoiding``, ``goal_reached`` or ``unreachable``. It knows only the
sensed world (:class:`~artveh_planner.obstacle_map.ObstacleMap`: accumulated scan points,
clustered), the goal and its own pose, as in the paper.

Modules (each imports only those above it):

* :mod:`.config`: :class:`BugPlannerConfig` (every setting, with its unit),
  :func:`config_from_scenario`, and ``Setup`` (what the vehicle and settings fix for a run).
* :mod:`.footprint`: predicted articulation, exact footprint clearance, covering discs,
  the escape circle (``FootprintScreen``).
* :mod:`.tick`: ``Tick``, what one planning update knows (state, sensed points, step sizes).
* :mod:`.rollouts`: the Paper D rollout (steps 2-4), the fallback fan, boundary following.
* :mod:`.candidates`: which rollouts an update makes, screened (``CandidateMaker``).
* :mod:`.selection`: the fallback score (named weights) and the preference order.
* :mod:`.behaviour`: the Bug state machine (``BugState``: hit points, boundary following,
  leave rule, loop detection).
* :mod:`.smoothing`: Bezier smoothing (eq 9) and the checks of the published path.
* :mod:`.escape`: the hybrid-A* escape when trapped (``escape_search``; behaviour ``escaping``).
* :mod:`.backup`: the trail driven and the backup along it (``back_up``; behaviour ``backing_up``).
* :mod:`.planner`: the facade :class:`BugPlanner` and its answer :class:`PlanResult`.

Paper D, steps 1-4 (what is implemented, and how the text was read)
--------------------------------------------------------------------
1. *Initialisation*: goal, speed V (the measured speed), d_min = ``safe_distance``,
   theta_min = ``safe_angle``, d_obs = ``sensing_range``, T = ``update_period``,
   articulation bound = ``VehicleParams.max_articulation``.
2. *Path update*: waypoints ``[X, Y, theta]_{k+1} = [X, Y, theta]_k + T [dX, dY, dtheta]``
   from the no-slip kinematics with the articulation held over the step, i.e. an exact arc
   of length ``V T`` and curvature ``kappa = sin(gamma)/(l1 cos(gamma) + l2)`` (the paper's
   Euler step replaced by its exact solution, :func:`artveh_model.geometry.arc_step`).
   Steering toward the goal: ``theta_g = atan2(Yg - Y, Xg - X)``, ``beta = wrap(theta_g -
   theta_k)`` and the curvature asked for is ``beta / heading_length`` (the "gamma produced
   from beta" of the paper, as a heading law that saturates for |beta| > ~0.2 rad), bounded
   by the articulation limit (with ``curvature_margin``) and by a curvature ramp
   (``curvature_ramp`` metres from 0 to the limit, standing for the finite articulation
   rate). When the goal lies inside the turning circle on its side the steps go straight (a
   constant-speed vehicle that turned would orbit the goal for ever) until it is
   ``goal_circle_hysteresis`` (1.2) turning radii from the circle's centre (hysteresis: room
   for the tangent run to the goal despite tracking lag).
3. *Obstacle avoidance*: at the candidate next waypoint ``P_{k+1}``, sensed points with
   ``Dis_obs < d_min`` whose bearing from ``P_{k+1}`` is within ``+-theta_min`` of the goal
   bearing ``theta_g`` are "in front" (the paper's garbled condition
   ``theta_obs,g < theta_min`` read as ``|theta_obs - theta_g| < theta_min`` with the
   bearing measured from the vehicle to the obstacle). While there are such points the
   steering change is doubled (``step3_gain``) away from them (a small turn first when beta
   is near zero, ``step3_initial_turn``; right when the points lie left of the goal bearing,
   or the side committed to this obstacle) and step 3 is repeated (at most
   ``step3_max_repeats`` times); when the doubled steering exceeds the articulation bound it
   saturates ("bounds cannot be met": the step is taken at the bound and the algorithm moves
   on, step 4).
4. *Goal*: when a waypoint is within ``goal_tolerance`` of the goal the horizon ends there;
   when P1 itself is, the mode is ``goal_reached`` and planning stops (the last path is
   kept; the run's orchestrator stops the vehicle, whose speed is exogenous).
*Smoothing* (eq 9), see :func:`smooth_waypoints`: the waypoints are the control polygon
of the clamped uniform B-spline of degree ``bezier_points - 1``, whose pieces are Bezier
curves of eq 9 with ``bezier_points`` control points (evaluated with
:mod:`artveh_model.bezier`'s basis). The path starts at P1 along the vehicle heading,
ends at the last waypoint, is curvature-continuous from 4 points on and is exactly the
single Bezier curve of eq 9 when there are as many control points as waypoints; more
control points cut corners more (Paper D Fig 6). ``bezier_points = 2``: the polyline.

Fidelity (issue 11): ``fidelity: thesis`` runs the steps above as written, plus the
flowchart's "small right or left turn" (an obstacle within d_min of the next waypoint but
none within theta_min of the goal bearing turns the step by ``small_turn_angle`` away from
the nearest point; ``small_turn``), eq 9 smoothing as written (``smoothing: bezier``:
windows of ``bezier_points`` waypoints, each one Bezier curve through its end points,
:func:`.smoothing.smooth_eq9`), and none of the extensions below: ``fallback_fan``,
``escape_circle``, ``arc_fallback``, ``boundary_following``, ``escape_search`` and ``back_up`` are named
switches, each on under ``extended`` (the default). Every plan is counted by the source of
the path it publishes (``PlanResult.replan_counts``, in ``/planner/status``).

Beyond the thesis
-----------------
(1) *Clearance of both bodies.* Every candidate waypoint sequence is checked with the
    articulated footprint (``artveh_model.footprint.body_polygons``: a 2 l1 x W rectangle
    on P1 and a 2 l2 x W rectangle on P2) at the *predicted* articulation: along a path of
    curvature kappa(s) followed by P1 without slip, the articulation obeys
    ``dgamma/ds = (kappa (l1 cos gamma + l2) - sin gamma) / l2`` (from eq 2.11 with
    ``theta1' = v kappa``), integrated from the measured gamma, so the rear body is where
    it will really be, cutting the inside of turns. Candidates are screened with discs
    covering each rectangle (``cKDTree`` distance queries; the discs contain the rectangle,
    so the screen is conservative); the smoothed path that is published is checked exactly
    (point-to-rectangle distances, equal to shapely's ``distance`` to ``body_polygons``)
    every ``check_spacing`` metres. Both require ``footprint_clearance`` to every sensed
    point (or, when the vehicle is already closer, no state closer than it is now, less
    ``clearance_slack``). Candidates: the Paper D rollout first; when its footprint is not
    clear, or there is no room to turn at its end (*escape circle*: a vehicle that cannot
    stop must keep a free full turn at the planning curvature, either way, at the end of its
    horizon; checked on the sensed points, unknown space free; see
    ``FootprintScreen.escape_free``), a fan of ``fan_size`` constant-curvature rollouts,
    scored by heading to the goal and by the side committed to the obstacle (chosen once per
    obstacle from the angular extent of its cluster, Paper D's clustering; the ``score_*``
    weights). Preference: clear with an escape circle, then the Paper D rollout if clear (in
    a corridor narrower than a turn nothing has an escape circle), then any clear
    candidate, then the one that stays clear longest.
(2) *No endless loops.* A *hit point* is recorded where the Paper D rollout first becomes
    blocked. Returning within ``revisit_radius`` of an earlier hit point without being
    closer to the goal, or travelling ``stall_distance`` without getting closer to the goal
    than before, switches to *boundary following* (Bug1/TangentBug style): the vehicle keeps
    the obstacle on the committed side at ``follow_distance`` (heading law on the sensed
    point nearest to a point ``follow_lookahead`` (one) turning radius ahead of P1, so that
    a wall ahead takes over from the wall alongside as soon as it is sensed; approach angle
    ``atan(error / R)``; then the same footprint-checked candidates and preferences). It
    leaves the boundary (TangentBug's rule) when the free straight distance toward the goal
    would bring it closer than the closest it has been while following, and the Paper D
    rollout is clear. Coming back to where following began (within ``revisit_radius``,
    heading within ``loop_heading_tolerance`` (90 deg), after at least
    ``2 pi revisit_radius + loop_extra_travel d_obs`` (2 d_obs) of travel) means the sensed
    boundary has been circumnavigated: ``unreachable`` (with ``escape_search``: after the
    search too, see (4)). So does travelling ``max_search_distance`` in all. Then planning
    stops and the last path is kept.
(4) *Escapes* (``escape_search``, :mod:`.escape`): trapped (a loop detected, no clear
    candidate for ``escape_blocked_updates`` plans, boundary following that cannot continue,
    the follow loop closed), the planner searches a kinematically feasible path to the goal
    on the map it has sensed (``artveh_planner.search.plan_path``) and follows it.
(5) *Backups* (``back_up``, :mod:`.backup`): a plan whose footprint is not clear (every
    candidate comes closer than ``footprint_clearance`` to what is sensed) makes the planner
    reverse along the trail it drove, ``backup_distance`` metres at ``backup_speed``: it asks
    for the speed and, tick by tick, the articulation of the trail (``PlanResult.drive``, the
    ``/planner/drive`` topic, executed by the MPC node), which retraces the path driven (the
    no-slip kinematics driven backwards). Backed up (or when the way back is no longer clear,
    or P1 has left it) it is trapped: an escape search from there, with what trapped it on
    the map. At most ``backup_limit`` backups a run.
(3) *Curvature limit.* Every smoothed path is checked against the articulation limit's
    curvature ``sin(gmax) / (l1 cos(gmax) + l2)`` (``VehicleParams.max_curvature``) with
    the analytic Bezier curvature of its samples (``path_spacing`` apart) before it is
    published; if it (or the footprint check) fails, the path falls back to the exact arcs
    of the waypoints (whose curvature is at most ``curvature_margin`` times the limit by
    construction; the clamped spline overshoots the waypoints' curvature by up to ~12 %
    near its ends, so this happens in turns at the limit). What was published is reported
    (``smoothing``, ``curvature_ok``, ``footprint_ok``).

Known limit without backups: the Paper D vehicle (turning radius 2.24 m, constant speed, no
reverse) needs about 2.8 m to turn away from a wall first sensed straight ahead and the sensor
reaches 3 m, so an unseen concave corner approached at an angle (a narrow square dead end)
can leave no collision-free forward option; ``test_narrow_square_u_trap_known_limit_without_backups``
records it, ``test_narrow_square_u_trap_is_left_by_backing_up`` the same U left by a backup.

Replanning happens every ``update_period`` (T); between updates the last plan is returned
(the node publishes it for every tick), unless new sensed points make it collide, which
triggers an immediate replan. Waypoints are ``V T`` apart and the horizon is the longer of
``lookahead_steps`` waypoints and the sensing range (nothing beyond it is known; at most
``max_horizon_steps``). Unknown space is treated as free (as every Bug algorithm does).

Cost: work that cannot change the plan is skipped, so an update stays within ~2 ms
(``scripts/bench_planner.py``). While following, the Paper D rollout is made only when the
straight run toward the goal gains (the leave rule's first test) and is cut where step 3
fires; a rollout without an escape circle sends the fallback fan to the same batched disc
screen; the exact footprint check sees only the points near the states that need it.

A new planner: a sibling subpackage of ``artveh_planner`` with the same facade (a class with
``update(t, state, speed, scan_points) -> PlanResult``, or a result with the same
``path``, ``mode`` and ``status_values()``), reusing :mod:`artveh_model.geometry`, the
footprint checks and the smoothing here; the planner node constructs it from the scenario.
"""
from __future__ import annotations

from .config import BugPlannerConfig, config_from_scenario
from .footprint import body_clearance, predict_articulation
from .planner import MODES, BugPlanner, PlanResult
from .rollouts import Rollout
from .smoothing import smooth_waypoints

__all__ = [
    "BugPlannerConfig",
    "BugPlanner",
    "PlanResult",
    "Rollout",
    "config_from_scenario",
    "smooth_waypoints",
    "predict_articulation",
    "body_clearance",
    "MODES",
]
