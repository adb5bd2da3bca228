"""The MPC search cost of one UAV's control sequence (thesis A.2.2 and A.4, eqs. A.5-A.18).

For the control sequence ``U = (u_0 .. u_{K-1})`` of UAV i, rolled out from the predicted
state ``x_0`` with the coordinated-turn model (A.4), the cost minimised is

    cost(U) = w_F F(x_K) - a sum_{k=1..K} G_k
              + b sum_k (u_v,k - u_v,k-1)^2 + c sum_k (u_phi,k - u_phi,k-1)^2
              + P sum_{k=1..K} sum_{j != i} [d_ijk < r_c] (1 + (r_c - d_ijk) / r_c)

* ``G_k`` is the reward of the cells this UAV newly covers up to step k (A.15-A.16): a
  cell counts once it is covered and was not already covered at k = 0, where
  ``y_0 = B^i | B^j | b^j`` (A.17: visited by anyone, or planned by the others). Summing
  the cumulative ``G_k`` over the horizon is the thesis's ``sum_k a J(x_k)`` with the sign
  that makes the objective *collect* reward, and it rewards collecting early (a cell
  covered at step k counts K - k + 1 times). The thesis writes +aJ in A.11 and -aJ in A.10
  while calling J both "visited" (A.15) and "unvisited" (A.2); with J = collected reward,
  A.10 + A.11 = F - a sum_{k=0..K} J(x_k), whose k = 0 term is a constant.
* A cell (m, n) is covered at x_k when all four corners are closer than R_e (A.16).
* ``F(x_K) = min over unvisited cells of |x_K - r_mn| / phi_mn`` (A.18, cells of zero reward
  excluded; 0 when every cell is visited), "unvisited" meaning not in y_0 and not covered
  along this rollout. ``w_F`` (default 1) is our addition for experiments.
* ``d_ijk`` is the distance at step k to the plan of UAV j (A.9). The penalty ``P`` (1e15)
  exceeds any value the rest of the cost can take, so any plan that keeps r_c beats any
  that breaks it; the depth term lets the swarm climb out of violations.

The kernels are numba ``@njit`` scalar loops; a per-context ``stamp`` array marks the
cells one rollout collected (``stamp == eval_id``) so the grid is never copied, and only
the few cells within reach of the sensor are tested at each step. The terminal minimum
scans a per-solve candidate list sorted by a lower bound, stopping early (exact).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from seacam.search.vehicle import step_nb

__all__ = ["CostWeights", "SEPARATION_PENALTY", "CostContext", "covered_cells",
           "evaluate_plans", "plan_states", "terminal_candidates"]

SEPARATION_PENALTY = 1e15

# indices into the float64 parameter vector passed to the kernels
P_K, P_TS, P_WS, P_WTO, P_RE, P_RC, P_A, P_B, P_C, P_WF, P_PEN = range(11)
P_N0, P_E0, P_CELL, P_X0N, P_X0E, P_X0C, P_UV1, P_UPHI1, P_M, P_N = range(11, 21)
P_REACH, P_INV = 21, 22
N_PARAMS = 23


@dataclass(frozen=True)
class CostWeights:
    """Weights of the cost: a (reward), b (airspeed change), c (roll change), w_F
    (terminal); thesis A.7.4 values a = 10000, b = c = 0."""

    a: float = 10000.0
    b: float = 0.0
    c: float = 0.0
    terminal: float = 1.0


@njit(cache=True, fastmath=True)
def _cover_step(north, east, params, rewards, visited0, stamp, eval_id):
    """Reward of the cells newly covered at (north, east), marking them in ``stamp``."""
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
    return gained


@njit(cache=True, fastmath=True)
def _terminal(north, east, stamp, eval_id, cand_ne, cand_inv2, cand_lb2, cand_idx):
    """A.18: min over unvisited cells of distance / reward (0 if none is left).

    ``cand_*`` are the candidate cells of this solve (see :func:`terminal_candidates`),
    sorted by a lower bound of their value so the scan stops early; squared values
    avoid square roots.
    """
    best2 = np.inf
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
    if best2 == np.inf:
        return 0.0
    return math.sqrt(best2)


def cover_reach_cells(sensor_radius_m: float, cell_m: float) -> float:
    """Largest along-axis offset (in cells) of a cell centre that can be covered: the
    nearest corners are then r_e / 2 off across, so sqrt(R_e^2 - r_e^2/4) - r_e / 2."""
    half = 0.5 * cell_m
    return (math.sqrt(max(sensor_radius_m**2 - half**2, 0.0)) - half) / cell_m


def terminal_candidates(grid, visited0, state0, reach_m, sensor_radius_m):
    """Cells that can be the minimiser of A.18 for any end point of this solve.

    Every end point lies within ``reach_m`` of ``state0``, and every cell still unvisited
    at the end point is farther than rho = R_e - r_e / sqrt(2) from it (closer cells are
    covered there). So value_c >= lb_c = max(rho, d_c - reach) / phi_c, and
    value_c <= ub_c = (d_c + reach) / phi_c; cells too far to be collected on the way
    bound the minimum by U = min ub_c, and only cells with lb_c <= U can win.

    Returns (centres_ne (C, 2), 1/phi^2 (C,), lb^2 (C,), flat index (C,)) sorted by lb.
    """
    rewards = grid.rewards.ravel()
    centres = grid.cell_centres_ne().reshape(-1, 2)
    keep = (np.asarray(visited0).ravel() == 0) & (rewards > 0)
    centres, phi, index = centres[keep], rewards[keep], np.flatnonzero(keep)
    dist = np.hypot(centres[:, 0] - state0[0], centres[:, 1] - state0[1])
    rho = max(sensor_radius_m - grid.cell_m / math.sqrt(2.0), 0.0)
    lower = np.maximum(rho, dist - reach_m) / phi
    safe = dist > reach_m + sensor_radius_m + grid.cell_m  # cannot be covered on the way
    if np.any(safe):
        bound = np.min((dist[safe] + reach_m) / phi[safe])
        sel = lower <= bound
        centres, phi, index, lower = centres[sel], phi[sel], index[sel], lower[sel]
    order = np.argsort(lower, kind="stable")
    return (np.ascontiguousarray(centres[order]), (1.0 / phi[order]) ** 2, lower[order] ** 2,
            index[order].astype(np.int64))


@njit(cache=True, fastmath=True)
def _rollout_cost(controls, params, rewards, visited0, stamp, eval_id, others,
                  cand_ne, cand_inv2, cand_lb2, cand_idx):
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
    for k in range(steps):
        u_v = controls[2 * k]
        u_phi = controls[2 * k + 1]
        smooth += params[P_B] * (u_v - prev_v) ** 2 + params[P_C] * (u_phi - prev_phi) ** 2
        prev_v = u_v
        prev_phi = u_phi
        north, east, course, _ = step_nb(north, east, course, u_v, u_phi,
                                         params[P_WS], params[P_WTO], ts)
        collected += _cover_step(north, east, params, rewards, visited0, stamp, eval_id)
        summed += collected
        for j in range(n_others):
            dn = north - others[j, k, 0]
            de = east - others[j, k, 1]
            d2 = dn * dn + de * de
            if d2 < r_c2:
                penalty += 1.0 + (params[P_RC] - math.sqrt(d2)) / params[P_RC]
    terminal = _terminal(north, east, stamp, eval_id, cand_ne, cand_inv2, cand_lb2, cand_idx)
    return (params[P_WF] * terminal - params[P_A] * summed + smooth
            + params[P_PEN] * penalty)


@njit(cache=True)
def _evaluate_many(positions, costs, params, rewards, visited0, stamp, counter, others,
                   cand_ne, cand_inv2, cand_lb2, cand_idx):
    """Costs of every row of ``positions`` (P, 2K) into ``costs`` (P,)."""
    for p in range(positions.shape[0]):
        counter[0] += 1
        costs[p] = _rollout_cost(positions[p], params, rewards, visited0, stamp, counter[0],
                                 others, cand_ne, cand_inv2, cand_lb2, cand_idx)


@njit(cache=True)
def covered_cells(points_ne, params, rewards, visited):
    """Mark in ``visited`` (flat uint8, updated in place) the cells covered from each of
    ``points_ne`` (T, 2); return the reward newly collected after each point (T,)."""
    stamp = np.zeros(visited.size, dtype=np.int64)
    gained = np.zeros(points_ne.shape[0])
    for t in range(points_ne.shape[0]):
        gained[t] = _cover_step(points_ne[t, 0], points_ne[t, 1], params, rewards, visited,
                                stamp, 1)
    for idx in range(visited.size):
        if stamp[idx] == 1:
            visited[idx] = 1
    return gained


class CostContext:
    """Everything one solve needs, packed for the kernels.

    Parameters
    ----------
    grid : SearchGrid
    visited0 : (M, N) bool, y_0 of A.17 (visited by all, or planned by the others)
    state0 : (3,) north_m, east_m, course_rad predicted at the start of the plan
    prev_controls : (2,) airspeed (m/s) and roll (rad) commanded before the plan
    others_ne : (J, K, 2) the other UAVs' planned positions at steps 1..K (m)
    steps, ts : horizon steps K and period T_s (s)
    wind : Wind; sensor_radius_m : R_e; separation_m : r_c; weights : CostWeights
    airspeed_max_mps : bounds how far a plan can reach (for the terminal search)
    """

    def __init__(self, grid, visited0, state0, prev_controls, others_ne, steps, ts, wind,
                 sensor_radius_m, separation_m, weights: CostWeights, airspeed_max_mps=22.0):
        rows, cols = grid.shape
        self.rewards = grid.rewards.ravel()
        self.visited0 = np.ascontiguousarray(np.asarray(visited0, dtype=np.uint8).ravel())
        reach = steps * ts * (airspeed_max_mps + wind.speed_mps) + grid.cell_m
        self.candidates = terminal_candidates(grid, self.visited0, state0, reach, sensor_radius_m)
        self.stamp = np.zeros(rows * cols, dtype=np.int64)
        self.counter = np.zeros(1, dtype=np.int64)
        others = np.asarray(others_ne, dtype=np.float64).reshape(-1, steps, 2)
        self.others = np.ascontiguousarray(others)
        params = np.zeros(N_PARAMS)
        params[[P_K, P_TS, P_WS, P_WTO, P_RE, P_RC]] = [steps, ts, wind.speed_mps, wind.to_rad,
                                                       sensor_radius_m, separation_m]
        params[[P_A, P_B, P_C, P_WF, P_PEN]] = [weights.a, weights.b, weights.c,
                                                weights.terminal, SEPARATION_PENALTY]
        params[[P_N0, P_E0, P_CELL]] = [grid.origin_ne[0], grid.origin_ne[1], grid.cell_m]
        params[[P_X0N, P_X0E, P_X0C]] = state0
        params[[P_UV1, P_UPHI1]] = prev_controls
        params[[P_M, P_N]] = [rows, cols]
        params[[P_REACH, P_INV]] = [cover_reach_cells(sensor_radius_m, grid.cell_m),
                                    1.0 / grid.cell_m]
        self.params = params
        self.steps = steps

    @property
    def kernel_args(self) -> tuple:
        return (self.params, self.rewards, self.visited0, self.stamp, self.counter, self.others,
                *self.candidates)

    def evaluate(self, positions: np.ndarray) -> np.ndarray:
        """(P, 2K) control vectors -> (P,) costs."""
        positions = np.ascontiguousarray(positions, dtype=np.float64)
        costs = np.empty(positions.shape[0])
        _evaluate_many(positions, costs, *self.kernel_args)
        return costs

    def separation_ok(self, controls: np.ndarray) -> bool:
        """True if the plan keeps at least r_c from every other plan at every step."""
        if self.others.shape[0] == 0:
            return True
        states = plan_states(self.params[[P_X0N, P_X0E, P_X0C]], controls, self.params[P_TS],
                             self.params[P_WS], self.params[P_WTO])
        gaps = np.linalg.norm(states[None, 1:, :2] - self.others, axis=-1)
        return bool(np.all(gaps >= self.params[P_RC]))


def evaluate_plans(context: CostContext, controls: np.ndarray) -> np.ndarray:
    """Costs of (P, K, 2) or (P, 2K) control sequences (airspeed m/s, roll rad)."""
    controls = np.asarray(controls, dtype=np.float64)
    return context.evaluate(controls.reshape(controls.shape[0], -1))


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


def plan_states(state0, controls, ts, wind_speed, wind_to) -> np.ndarray:
    """(K+1, 3) states of a control vector (2K,) or (K, 2) from ``state0`` (A.4)."""
    return _plan_states(np.asarray(state0, float), np.ascontiguousarray(np.ravel(controls), float),
                        float(ts), float(wind_speed), float(wind_to))
