"""The autoland mission's per-step mode logic, compiled: one kernel over the batch.

Each control step, for every vehicle, :func:`mission_step` forms the deck estimate the
references use (the thesis's heave filter, the AR or component model once ready, or the
true deck), the search waypoint, the goal, the speed- and acceleration-limited position
references and the sink-rate command of the landing (Eq. 7-104..7-107), writes the
controller's reference row, and says which mode each vehicle asks to switch to. The
switches themselves (their side effects on the filters, the log of switch times) and the
once-a-frame camera work stay in :class:`buoyland.mission.autoland.Mission`, in Python: they run
on a few steps in a thousand.

The arithmetic is the NumPy form's, in the same order per vehicle (``np.where`` becomes an
``if``; the sum of a row of three squares is sequential in both), so a campaign's runs are
the same to the bit (``tests/campaign/test_campaign.py``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..core.frames import body_to_ned

__all__ = ["mission_step", "limit_row", "STAY"]

#: the mission's modes, in the order of ``buoyland.mission.autoland.MODES``
SEARCH, TRACKING, OBSERVATION, LAND_INERTIAL, LAND_RELATIVE = range(5)
#: the request of a vehicle that stays in its mode
STAY = -1

# the settings row of mission_step (``step_settings``)
(S_OBS_H, S_SEARCH_H, S_SINK, S_REL_H, S_RESET, S_DT, S_VH, S_AH, S_VZ, S_AZ, S_ACQUIRE,
 S_CONV_STD, S_LOST, S_ALIGN, S_MAX_OBS, S_HOLD_GAIN, S_GATE_H,
 S_GATE_GAIN) = range(18)  # fmt: skip
N_SETTINGS = 18

# the flags row of mission_step
(F_VALIDITY, F_MODEL, F_TRUTH, F_LULL, F_STARTED, F_SETTLE, F_COV) = range(7)
N_FLAGS = 7

# the reference row's columns (control.linear's R_POS, R_PSI, R_VFF, R_ZMODE)


@njit(cache=True)
def _maximum(a: float, b: float) -> float:
    """``np.maximum`` of two floats: a NaN in either gives NaN."""
    return a if a >= b or a != a else b


@njit(cache=True)
def limit_row(pos: np.ndarray, vel: np.ndarray, goal: np.ndarray, vmax: float, amax: float,
              dt: float, e: np.ndarray, dv: np.ndarray) -> None:  # fmt: skip
    """One vehicle's speed- and acceleration-limited reference toward ``goal`` (D values
    each), in place (:func:`buoyland.mission.autoland.limited_reference`); ``e`` and ``dv`` are
    scratch of length D."""
    dims = pos.shape[0]
    d2 = 0.0
    for k in range(dims):
        e[k] = goal[k] - pos[k]
        d2 += e[k] * e[k]
    d = math.sqrt(d2)
    speed = min(vmax, math.sqrt(2.0 * amax * d))
    scale = speed / max(d, 1e-12) if d > 1e-12 else 0.0
    dv2 = 0.0
    for k in range(dims):
        dv[k] = e[k] * scale - vel[k]
        dv2 += dv[k] * dv[k]
    dvn = math.sqrt(dv2)
    lim = amax * dt / max(dvn, 1e-12) if dvn > amax * dt else 1.0
    for k in range(dims):
        vel[k] += dv[k] * lim
        pos[k] += vel[k] * dt


@njit(cache=True)
def mission_step(
    t: float,
    xh: np.ndarray,
    mode: np.ndarray,
    seen: np.ndarray,
    missing: np.ndarray,
    waypoint: np.ndarray,
    spiral: np.ndarray,
    anchor: np.ndarray,
    target: np.ndarray,
    deck: np.ndarray,
    heave_valid: np.ndarray,
    heave_last: np.ndarray,
    step: int,
    heave_taken: np.ndarray,
    heave_omega2: np.ndarray,
    model_ready: np.ndarray,
    model_z: np.ndarray,
    model_z_dot: np.ndarray,
    truth_z: np.ndarray,
    truth_z_dot: np.ndarray,
    committed: np.ndarray,
    cleared: np.ndarray,
    cov: np.ndarray,
    heave_converged: np.ndarray,
    heave_started: np.ndarray,
    t_observe: np.ndarray,
    forced: np.ndarray,
    prev_pos: np.ndarray,
    prev_vel: np.ndarray,
    ref_h: np.ndarray,
    ref_vh: np.ndarray,
    ref_z: np.ndarray,
    ref_vz: np.ndarray,
    goal: np.ndarray,
    settings: np.ndarray,
    flags: np.ndarray,
    cols: np.ndarray,
    out: np.ndarray,
    request: np.ndarray,
    height: np.ndarray,
    holding: np.ndarray,
    running: np.ndarray,
) -> None:
    """One control step of the mission's mode logic for every vehicle still ``running`` (module
    docstring); an ended vehicle's rows are left as they were, and it requests nothing.

    ``mode`` is each vehicle's mode at the start of the step; ``request`` gets the mode it
    asks for (:data:`STAY` for none), ``height`` its height above the deck estimate and
    ``holding`` whether it holds for a lull (``deck_strategy = 'lull'``); a committed vehicle
    not yet ``cleared`` stops its descent at the gate (the setting ``S_GATE_H`` over the deck,
    0: none) and holds there, following the deck (at relative_height while the target is
    lost, ``S_LOST`` frames and more); ``goal`` where its
    references go (NED; the height its own in the landing); ``forced`` is set
    where the observation timed out unconverged, ``waypoint`` advanced in search. ``cols``
    holds the reference row's columns (position, yaw, velocity feed-forward, height mode).
    """
    n = xh.shape[0]
    c_pos, c_psi, c_vff, c_zmode = cols[0], cols[1], cols[2], cols[3]
    obs_h, search_h = settings[S_OBS_H], settings[S_SEARCH_H]
    sink_rate, rel_h, dt = settings[S_SINK], settings[S_REL_H], settings[S_DT]
    last_wp = spiral.shape[0] - 1
    e = np.empty(2)
    dv = np.empty(2)
    goal_z = np.empty(1)
    for i in range(n):
        if not running[i]:
            request[i] = STAY
            holding[i] = False
            continue
        out[i, c_psi] = 0.0
        m = mode[i]
        search = m == SEARCH
        near = m == TRACKING or m == OBSERVATION
        land = m >= LAND_INERTIAL
        # search: the anchor, then the coverage spiral while nothing is in view
        w = min(waypoint[i], last_wp)
        wpn, wpe = anchor[0] + spiral[w, 0], anchor[1] + spiral[w, 1]
        arrived = math.hypot(xh[i, 0] - wpn, xh[i, 1] - wpe) < 1.0
        if search and arrived and seen[i] == 0:
            waypoint[i] += 1
        h_ref = deck[i] + obs_h
        goal[i, 0] = wpn if search else target[i, 0]
        goal[i, 1] = wpe if search else target[i, 1]
        goal_z[0] = -(deck[i] + search_h) if search else -h_ref
        goal[i, 2] = xh[i, 2] if land else goal_z[0]
        # the deck now: the Section 6-2 filter's estimate (carried from its image's time
        # along its own oscillator, 'validity'), else the mean of the recent measurements
        z_est, z_dot_est = heave_last[i, 0], heave_last[i, 1]
        if flags[F_VALIDITY]:
            lag = (step - heave_taken[i]) * dt
            om = math.sqrt(_maximum(heave_omega2[i], 1e-12))
            c, s = math.cos(om * lag), math.sin(om * lag)
            z_est, z_dot_est = z_est * c + z_dot_est / om * s, z_dot_est * c - z_est * om * s
        if heave_valid[i]:
            deck_now = z_est + heave_last[i, 2]
            z_dot = z_dot_est
        else:
            deck_now = deck[i]
            z_dot = 0.0
        if flags[F_MODEL] and model_ready[i]:  # the AR or component model, once ready
            deck_now = model_z[i]
            z_dot = model_z_dot[i]
        if flags[F_TRUTH]:  # PerfectWithDeck: the deck is known too
            deck_now = truth_z[i]
            z_dot = truth_z_dot[i]
        if m == LAND_INERTIAL:
            sink = sink_rate  # Eq. 7-105
        elif m == LAND_RELATIVE:
            sink = sink_rate - z_dot
        else:
            sink = 0.0
        height[i] = -xh[i, 2] - deck_now
        holding[i] = flags[F_LULL] and m == LAND_RELATIVE and not committed[i]
        if holding[i]:  # follow the deck at relative_height until the lull
            sink = -z_dot + settings[S_HOLD_GAIN] * (height[i] - rel_h)
        elif settings[S_GATE_H] > 0.0 and m == LAND_RELATIVE and committed[i] and not cleared[i]:
            # down at the design sink rate to the gate, then follow the deck there; with the
            # target lost, back up to relative_height, where the camera sees farther off
            gate_h = rel_h if missing[i] >= settings[S_LOST] else settings[S_GATE_H]
            sink = -z_dot + min(sink_rate, settings[S_GATE_GAIN] * (height[i] - gate_h))
        # the velocity estimate in NED (T_BN of Eq. 3-6), for the jump test next step
        cf, sf = math.cos(xh[i, 6]), math.sin(xh[i, 6])
        ct, st = math.cos(xh[i, 7]), math.sin(xh[i, 7])
        cp, sp = math.cos(xh[i, 8]), math.sin(xh[i, 8])
        bx, by, bz = xh[i, 3], xh[i, 4], xh[i, 5]
        vn, ve, vd = body_to_ned(cf, sf, ct, st, cp, sp, bx, by, bz)
        if flags[F_STARTED]:  # a navigation reset (a jump in the estimate) moves the references
            j0 = xh[i, 0] - (prev_pos[i, 0] + prev_vel[i, 0] * dt)
            j1 = xh[i, 1] - (prev_pos[i, 1] + prev_vel[i, 1] * dt)
            j2 = xh[i, 2] - (prev_pos[i, 2] + prev_vel[i, 2] * dt)
            if math.sqrt(j0 * j0 + j1 * j1 + j2 * j2) > settings[S_RESET]:
                ref_h[i, 0] += j0
                ref_h[i, 1] += j1
                ref_z[i, 0] += j2
        prev_pos[i, 0], prev_pos[i, 1], prev_pos[i, 2] = xh[i, 0], xh[i, 1], xh[i, 2]
        prev_vel[i, 0], prev_vel[i, 1], prev_vel[i, 2] = vn, ve, vd
        if flags[F_SETTLE]:  # the references leave the state the vehicles are in
            ref_h[i, 0], ref_h[i, 1] = xh[i, 0], xh[i, 1]
            ref_z[i, 0] = xh[i, 2]
            ref_vh[i, 0], ref_vh[i, 1] = 0.0, 0.0
            ref_vz[i, 0] = 0.0
        limit_row(ref_h[i], ref_vh[i], goal[i, 0:2], settings[S_VH], settings[S_AH], dt, e, dv)
        limit_row(ref_z[i], ref_vz[i], goal_z, settings[S_VZ], settings[S_AZ], dt, e, dv)
        if land:  # Eq. 7-104..7-107: the height is the vehicle's own, the sink rate the command
            ref_z[i, 0] = xh[i, 2]
            ref_vz[i, 0] = sink
        out[i, c_pos], out[i, c_pos + 1], out[i, c_pos + 2] = ref_h[i, 0], ref_h[i, 1], ref_z[i, 0]
        out[i, c_zmode] = 0.0 if land else 1.0
        out[i, c_vff], out[i, c_vff + 1] = ref_vh[i, 0], ref_vh[i, 1]
        out[i, c_vff + 2] = sink if land else ref_vz[i, 0]  # Eq. 7-107 (NED down)
        # the transitions, on the mode at the start of the step
        request[i] = STAY
        if search:
            if flags[F_COV]:
                a, b = cov[i, 0, 0], cov[i, 1, 1]
                std = math.sqrt(_maximum(a, b))
            else:
                std = 0.0
            if seen[i] >= settings[S_ACQUIRE] and std < settings[S_CONV_STD]:
                request[i] = TRACKING
        elif near:
            if missing[i] >= settings[S_LOST]:
                request[i] = SEARCH
            elif m == TRACKING:
                herr = math.hypot(xh[i, 0] - target[i, 0], xh[i, 1] - target[i, 1])
                tol = settings[S_ALIGN]
                if herr < tol and abs(-xh[i, 2] - h_ref) < tol:
                    request[i] = OBSERVATION
            else:
                conv = heave_converged[i] or (flags[F_MODEL] and model_ready[i])
                late = not conv and heave_started[i] and t - t_observe[i] >= settings[S_MAX_OBS]
                if late:
                    forced[i] = True
                if conv or late:
                    request[i] = LAND_INERTIAL
        elif m == LAND_INERTIAL and height[i] < rel_h:
            request[i] = LAND_RELATIVE
