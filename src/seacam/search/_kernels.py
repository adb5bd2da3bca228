"""All numba kernels of seacam.search, in one module.

numba's on-disk cache (``cache=True``) is invalidated only when the file of the cached
function changes, not when a kernel it calls changes in another file; keeping every
kernel here keeps the cache coherent. The public, documented wrappers live in
``vehicle``, ``cost`` and ``pso``; the cost function itself is documented in ``cost``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

GRAVITY = 9.81  # m/s^2, as in A.2.1
# fast-math without the no-NaN / no-inf assumptions (sentinels must compare correctly)
FAST = {"nsz", "arcp", "contract", "afn", "reassoc"}
NONE_LEFT = 1e300  # finite sentinel: no unvisited cell found

# indices into the float64 parameter vector passed to the kernels
P_K, P_TS, P_WS, P_WTO, P_RE, P_RC, P_A, P_B, P_C, P_WF, P_PEN = range(11)
P_N0, P_E0, P_CELL, P_X0N, P_X0E, P_X0C, P_UV1, P_UPHI1, P_M, P_N = range(11, 21)
P_REACH, P_INV, P_TMODE, P_BAND, P_POTW, P_POTL = 21, 22, 23, 24, 25, 26
N_PARAMS = 27


@njit(cache=True, fastmath=FAST)
def step_nb(north, east, course, u_v, u_phi, wind_speed, wind_to, ts):
    """One forward-Euler step (A.4) of the coordinated turn in wind (A.1-A.3); scalars.

    Returns (north, east, course, ground_speed). The ground speed is the along-course
    sum of air and wind velocity, equal to A.2 since their cross-course parts cancel.
    """
    c = math.cos(course)
    s = math.sin(course)
    # sin/cos of (psi_w - chi) by angle addition: one sincos per step
    sw = math.sin(wind_to) * c - math.cos(wind_to) * s
    cw = math.cos(wind_to) * c + math.sin(wind_to) * s
    sin_crab = wind_speed / u_v * sw           # sin(chi - psi), from A.3
    cos_crab = math.sqrt(1.0 - sin_crab * sin_crab)
    v_g = u_v * cos_crab + wind_speed * cw     # A.2
    course_rate = GRAVITY / v_g * math.tan(u_phi) * cos_crab  # A.1, cos(chi - psi)
    return north + ts * v_g * c, east + ts * v_g * s, course + ts * course_rate, v_g


@njit(cache=True, fastmath=FAST)
def _cover_step(north, east, params, rewards, visited0, stamp, eval_id, log):
    """Reward of the cells newly covered at (north, east), marking them in ``stamp`` and
    appending their flat indices to ``log`` (``log[0]`` counts them; a log of size 1
    records nothing, and one that is full stops recording)."""
    cell = params[P_CELL]
    r_e = params[P_RE]
    rows = int(params[P_M])
    cols = int(params[P_N])
    reach = params[P_REACH]  # cell centres farther than this along an axis cannot be covered
    if reach <= 0.0:
        return 0.0
    u = (north - params[P_N0]) * params[P_INV] - 0.5
    v = (east - params[P_E0]) * params[P_INV] - 0.5
    i_lo = max(int(math.ceil(u - reach)), 0)
    i_hi = min(int(math.floor(u + reach)), rows - 1)
    j_lo = max(int(math.ceil(v - reach)), 0)
    j_hi = min(int(math.floor(v + reach)), cols - 1)
    r2 = r_e * r_e
    gained = 0.0
    for i in range(i_lo, i_hi + 1):
        lo_n = params[P_N0] + i * cell
        far_n = max(abs(north - lo_n), abs(north - lo_n - cell))
        for j in range(j_lo, j_hi + 1):
            idx = i * cols + j
            if visited0[idx] or stamp[idx] == eval_id:
                continue
            lo_e = params[P_E0] + j * cell
            far_e = max(abs(east - lo_e), abs(east - lo_e - cell))
            if far_n * far_n + far_e * far_e < r2:  # all four corners within R_e
                stamp[idx] = eval_id
                gained += rewards[idx]
                if log[0] + 1 < log.shape[0]:
                    log[0] += 1
                    log[log[0]] = idx
    return gained


@njit(cache=True, fastmath=FAST)
def _terminal_max_reward(north, east, stamp, eval_id, cand_ne, cand_phi, cand_idx, band):
    """F after section A.2: distance to the nearest cell unvisited at the start of the
    solve (not in y_0) whose reward is at least ``band`` x the highest such reward (band
    = 1: the cell of highest reward); 0 if none is left. ``cand_*`` sorted by reward,
    highest first.

    Cells this rollout covers stay targets on purpose: if covering the target removed
    it, F would jump to the next target, and once a*phi*(K - k + 1) of a late, small
    reward is below that jump the best plan hovers just outside coverage of the target
    (R_e - r_e / sqrt(2) from its centre) for ever (benchmark, 1 UAV, run 4: POS stuck
    at 0.47 from 15 to 40 min). ``stamp``/``eval_id`` are kept for the shared signature.
    """
    best2 = NONE_LEFT
    top = -1.0
    for c in range(cand_idx.shape[0]):
        if top < 0.0:
            top = cand_phi[c] * band
        elif cand_phi[c] < top:
            break
        dn = north - cand_ne[c, 0]
        de = east - cand_ne[c, 1]
        d2 = dn * dn + de * de
        if d2 < best2:
            best2 = d2
    if best2 >= NONE_LEFT:
        return 0.0
    return math.sqrt(best2)


@njit(cache=True, fastmath=FAST)
def _terminal(north, east, stamp, eval_id, cand_ne, cand_inv2, cand_lb2, cand_idx):
    """A.18: min over unvisited cells of distance / reward (0 if none is left).

    ``cand_*`` are the candidate cells of this solve (see :func:`terminal_candidates`),
    sorted by a lower bound of their value so the scan stops early; squared values
    avoid square roots.
    """
    best2 = NONE_LEFT
    for c in range(cand_idx.shape[0]):
        if cand_lb2[c] >= best2:
            break
        if stamp[cand_idx[c]] == eval_id:
            continue
        dn = north - cand_ne[c, 0]
        de = east - cand_ne[c, 1]
        value2 = (dn * dn + de * de) * cand_inv2[c]
        if value2 < best2:
            best2 = value2
    if best2 >= NONE_LEFT:
        return 0.0
    return math.sqrt(best2)


@njit(cache=True, fastmath=FAST)
def _potential_at(north, east, params, rewards, potential, log):
    """The reward potential left at (north, east): ``potential`` (the y_0-unvisited
    rewards smoothed by exp(-d^2 / 2L^2), at the cell centres) bilinearly interpolated
    (held at the edge outside the grid), less the smoothed reward of the cells this
    rollout collected (``log``), so a plan is not paid twice for what it collects."""
    rows = int(params[P_M])
    cols = int(params[P_N])
    u = min(max((north - params[P_N0]) * params[P_INV] - 0.5, 0.0), rows - 1.0)
    v = min(max((east - params[P_E0]) * params[P_INV] - 0.5, 0.0), cols - 1.0)
    i = min(int(u), rows - 2) if rows > 1 else 0
    j = min(int(v), cols - 2) if cols > 1 else 0
    fu = u - i
    fv = v - j
    i1 = min(i + 1, rows - 1)
    j1 = min(j + 1, cols - 1)
    value = ((1.0 - fu) * ((1.0 - fv) * potential[i * cols + j] + fv * potential[i * cols + j1])
             + fu * ((1.0 - fv) * potential[i1 * cols + j] + fv * potential[i1 * cols + j1]))
    cell = params[P_CELL]
    inv_2l2 = 0.5 / (params[P_POTL] * params[P_POTL])
    for c in range(1, log[0] + 1):
        idx = log[c]
        dn = north - (params[P_N0] + (idx // cols + 0.5) * cell)
        de = east - (params[P_E0] + (idx % cols + 0.5) * cell)
        value -= rewards[idx] * math.exp(-(dn * dn + de * de) * inv_2l2)
    return value


@njit(cache=True, fastmath=FAST)
def _rollout_cost(controls, params, rewards, visited0, stamp, eval_id, others,
                  cand_ne, cand_inv2, cand_lb2, cand_idx, potential, log):
    """Cost of one control vector ``controls`` = (u_v0, u_phi0, u_v1, ...) (module doc)."""
    steps = int(params[P_K])
    ts = params[P_TS]
    north = params[P_X0N]
    east = params[P_X0E]
    course = params[P_X0C]
    prev_v = params[P_UV1]
    prev_phi = params[P_UPHI1]
    r_c2 = params[P_RC] * params[P_RC]
    collected = 0.0
    summed = 0.0
    smooth = 0.0
    penalty = 0.0
    n_others = others.shape[0]
    log[0] = 0
    for k in range(steps):
        u_v = controls[2 * k]
        u_phi = controls[2 * k + 1]
        smooth += params[P_B] * (u_v - prev_v) ** 2 + params[P_C] * (u_phi - prev_phi) ** 2
        prev_v = u_v
        prev_phi = u_phi
        north, east, course, _ = step_nb(north, east, course, u_v, u_phi,
                                         params[P_WS], params[P_WTO], ts)
        collected += _cover_step(north, east, params, rewards, visited0, stamp, eval_id, log)
        summed += collected
        for j in range(n_others):
            dn = north - others[j, k, 0]
            de = east - others[j, k, 1]
            d2 = dn * dn + de * de
            if d2 < r_c2:
                penalty += 1.0 + (params[P_RC] - math.sqrt(d2)) / params[P_RC]
    if params[P_TMODE] == 0.0:
        terminal = _terminal_max_reward(north, east, stamp, eval_id, cand_ne, cand_inv2, cand_idx,
                                        params[P_BAND])
    else:
        terminal = _terminal(north, east, stamp, eval_id, cand_ne, cand_inv2, cand_lb2, cand_idx)
    if params[P_POTW] != 0.0:
        terminal_potential = _potential_at(north, east, params, rewards, potential, log)
        summed += params[P_POTW] * terminal_potential
    return (params[P_WF] * terminal - params[P_A] * summed + smooth
            + params[P_PEN] * penalty)


@njit(cache=True)
def _evaluate_many(positions, costs, params, rewards, visited0, stamp, counter, others,
                   cand_ne, cand_inv2, cand_lb2, cand_idx, potential, log):
    """Costs of every row of ``positions`` (P, 2K) into ``costs`` (P,)."""
    for p in range(positions.shape[0]):
        counter[0] += 1
        costs[p] = _rollout_cost(positions[p], params, rewards, visited0, stamp, counter[0],
                                 others, cand_ne, cand_inv2, cand_lb2, cand_idx, potential, log)


@njit(cache=True)
def covered_cells(points_ne, params, rewards, visited):
    """Mark in ``visited`` (flat uint8, updated in place) the cells covered from each of
    ``points_ne`` (T, 2); return the reward newly collected after each point (T,)."""
    stamp = np.zeros(visited.size, dtype=np.int64)
    gained = np.zeros(points_ne.shape[0])
    no_log = np.zeros(1, dtype=np.int64)
    for t in range(points_ne.shape[0]):
        gained[t] = _cover_step(points_ne[t, 0], points_ne[t, 1], params, rewards, visited,
                                stamp, 1, no_log)
    for idx in range(visited.size):
        if stamp[idx] == 1:
            visited[idx] = 1
    return gained


@njit(cache=True)
def _l1_roll(waypoints, start_ne, target, north, east, course, airspeed, wind_speed, wind_to,
             roll_max, lookahead):
    """The L1 law of seacam.search.mission.WaypointFollower at one state: returns (roll
    rad, leg index after skipping the legs done); roll 0 after the last waypoint."""
    n_way = waypoints.shape[0]
    while target < n_way:
        if target == 0:
            a_n, a_e = start_ne[0], start_ne[1]
        else:
            a_n, a_e = waypoints[target - 1, 0], waypoints[target - 1, 1]
        b_n, b_e = waypoints[target, 0], waypoints[target, 1]
        length = max(math.hypot(b_n - a_n, b_e - a_e), 1e-9)
        u_n = (b_n - a_n) / length
        u_e = (b_e - a_e) / length
        along = (north - a_n) * u_n + (east - a_e) * u_e
        if along >= length or math.hypot(b_n - north, b_e - east) < 0.25 * lookahead:
            target += 1
            continue
        reach = min(along + lookahead, length + lookahead)
        to_n = a_n + u_n * reach - north
        to_e = a_e + u_e * reach - east
        psi = course - math.asin(wind_speed / airspeed * math.sin(wind_to - course))
        v_n = airspeed * math.cos(psi) + wind_speed * math.cos(wind_to)
        v_e = airspeed * math.sin(psi) + wind_speed * math.sin(wind_to)
        eta = math.atan2(v_n * to_e - v_e * to_n, v_n * to_n + v_e * to_e)
        accel = 2.0 * (v_n * v_n + v_e * v_e) * math.sin(eta) / max(math.hypot(to_n, to_e), 1.0)
        return min(max(math.atan(accel / GRAVITY), -roll_max), roll_max), target
    return 0.0, target


@njit(cache=True)
def _l1_controls(waypoints, start_ne, target, state, airspeed, wind_speed, wind_to, roll_max,
                 lookahead, steps, ts):
    """(steps, 2) airspeed and roll of following the L1 law from ``state`` for ``steps``
    periods of ``ts`` s, the roll held over each period."""
    out = np.empty((steps, 2))
    n, e, c = state[0], state[1], state[2]
    for k in range(steps):
        roll, target = _l1_roll(waypoints, start_ne, target, n, e, c, airspeed, wind_speed,
                                wind_to, roll_max, lookahead)
        out[k, 0] = airspeed
        out[k, 1] = roll
        n, e, c, _ = step_nb(n, e, c, airspeed, roll, wind_speed, wind_to, ts)
    return out


@njit(cache=True)
def _plan_states(state0, controls, ts, wind_speed, wind_to):
    steps = controls.shape[0] // 2
    out = np.empty((steps + 1, 3))
    out[0] = state0
    n, e, c = state0[0], state0[1], state0[2]
    for k in range(steps):
        n, e, c, _ = step_nb(n, e, c, controls[2 * k], controls[2 * k + 1], wind_speed, wind_to, ts)
        out[k + 1, 0] = n
        out[k + 1, 1] = e
        out[k + 1, 2] = c
    return out


@njit(cache=True)
def _uniform(state):
    """xorshift64* -> float in [0, 1); ``state`` is a (1,) uint64 array."""
    x = state[0]
    x ^= x >> np.uint64(12)
    x ^= x << np.uint64(25)
    x ^= x >> np.uint64(27)
    state[0] = x
    return float((x * np.uint64(2685821657736338717)) >> np.uint64(11)) * (1.0 / 9007199254740992.0)


@njit(cache=True)
def _init_swarm(x, v, lo, hi, rng_state):
    for p in range(x.shape[0]):
        for d in range(x.shape[1]):
            span = hi[d] - lo[d]
            x[p, d] = lo[d] + span * _uniform(rng_state)
            v[p, d] = span * (2.0 * _uniform(rng_state) - 1.0) * 0.1


@njit(cache=True)
def _evaluate_swarm(x, costs, params, rewards, visited0, stamp, counter, others,
                    cand_ne, cand_inv2, cand_lb2, cand_idx, potential, log):
    for p in range(x.shape[0]):
        counter[0] += 1
        costs[p] = _rollout_cost(x[p], params, rewards, visited0, stamp, counter[0], others,
                                 cand_ne, cand_inv2, cand_lb2, cand_idx, potential, log)


@njit(cache=True)
def _iterate(x, v, best_x, best_cost, g_index, n_iter, lo, hi, coeffs, rng_state, costs,
             params, rewards, visited0, stamp, counter, others, cand_ne, cand_inv2, cand_lb2,
             cand_idx, potential, log):
    """Run ``n_iter`` PSO iterations in place; ``g_index[0]`` is the best particle."""
    w, c1, c2 = coeffs[0], coeffs[1], coeffs[2]
    n_part, dims = x.shape
    for _ in range(n_iter):
        g = g_index[0]
        for p in range(n_part):
            for d in range(dims):
                span = hi[d] - lo[d]
                vel = (w * v[p, d] + c1 * _uniform(rng_state) * (best_x[p, d] - x[p, d])
                       + c2 * _uniform(rng_state) * (best_x[g, d] - x[p, d]))
                vel = min(max(vel, -span), span)
                pos = x[p, d] + vel
                if pos < lo[d]:
                    pos = lo[d]
                    vel = 0.0
                elif pos > hi[d]:
                    pos = hi[d]
                    vel = 0.0
                x[p, d] = pos
                v[p, d] = vel
        _evaluate_swarm(x, costs, params, rewards, visited0, stamp, counter, others, cand_ne,
                        cand_inv2, cand_lb2, cand_idx, potential, log)
        for p in range(n_part):
            if costs[p] < best_cost[p]:
                best_cost[p] = costs[p]
                for d in range(dims):
                    best_x[p, d] = x[p, d]
        g = 0
        for p in range(1, n_part):
            if best_cost[p] < best_cost[g]:
                g = p
        g_index[0] = g
