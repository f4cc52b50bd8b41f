"""Compiled per-step kernels of the RBF networks: activations (8), output, weight law (63), and
PRBFNN's pruning (75) and adding (13)–(16). Batched over runs, one run at a time.
"""

# The networks call these at every physics step. In numpy the same step is a few dozen array calls
# of a few µs each on (B, N_max) arrays, most of it per-call overhead at B = 1; compiled, it is one
# pass over the node slots per run. Every run is computed by the same loop whatever B is, so row b
# of a batch gets exactly the bits a batch of one gets.
#
# Arrays (B runs, N node slots, L inputs, n outputs), all float64 unless noted:
#
# - ``u`` (B, L) normalized network input; ``centres`` (B, N, L); ``widths`` (B, N);
#   ``active`` (B, N) bool; ``weights`` (B, N, n); ``e_v`` (B, n);
# - outputs ``f_hat`` (B, n), ``s`` (B, N) (zero in free slots), ``d2`` (B, N) (inf in free slots).
#
# Free slots always hold zero weights (pruning and adding zero them), so skipping them is exact.
#
# The kernels take their arrays in a few groups (plain tuples, which numba passes as cheaply as
# separate arguments; the names below are their fields, in order):
#
# - ``net`` = (centres, widths, active, weights): the node slots, updated in place;
# - ``arm`` = (q, q̇, q_r, q̇_r, q̈_r, τ_e), each (B, n): the inputs of the torque law;
# - ``law`` = (gains (2, n) rows ``KP``, ``KV``; nn_joints (k,) int; bounds (2, L) rows ``LOW``,
#   ``HIGH``): the torque law's constants;
# - ``out`` = (f_hat, s, d2) of a network step, and (τ, e_v, u, f_hat, s, d2) of a torque step;
# - per joint (``joint_torque_step``): ``net`` holds one network per (run, joint) pair, in rows
#   r = b k + c for the k ``nn_joints`` (R = B k rows, L = 4, one output each); ``law``'s bounds
#   are (2, k, 4), rows ``LOW``, ``HIGH``, one box per network; ``out`` = (τ, e_v, u, f_hat, s,
#   d2, e_net, f_net) with u, s, d2 of the R networks and e_net, f_net (R, 1) their e_v and F̂;
# - PRBFNN's ``window`` (2, B, N) rows ``MAX``, ``AGE``; ``counters`` (4, B) int rows ``ADDED``,
#   ``PRUNED``, ``REFUSED``, ``COUNT``; ``rule`` (7,) float entries ``WINDOW_S`` ..
#   ``WIDTH0`` (the pruning and adding parameters of (75) and (13)–(16)).

from __future__ import annotations

import numba
import numpy as np

KP, KV = 0, 1  # rows of law.gains: K_p, K_v of (61)-(62) (n,)
LOW, HIGH = 0, 1  # rows of law.bounds: the lattice box of Z (L,)
MAX, AGE = 0, 1  # rows of window: max S_i in the current window, its age [s] (B, N)
ADDED, PRUNED, REFUSED, COUNT = 0, 1, 2, 3  # rows of counters (B,): adds, prunes, refused, nodes
# entries of rule: window [s] and threshold pi of (75), repeat (1.0 / 0.0), m' of (14),
# threshold mu of (15), gamma of (13), the width of a node added with no node left
WINDOW_S, PRUNE_THRESHOLD, REPEAT, N_CLOSEST, ADD_THRESHOLD, GAMMA, WIDTH0 = range(7)
RULE_SIZE = 7


@numba.njit(cache=True)
def _run_step(
    b: int, u: np.ndarray, centres: np.ndarray, widths: np.ndarray, active: np.ndarray,
    weights: np.ndarray, e_v: np.ndarray, step: float, decay: float,
    f_hat: np.ndarray, s: np.ndarray, d2: np.ndarray,
) -> None:  # fmt: skip
    """``network_step`` of run b."""
    n_slots, dim = centres.shape[1:]
    n_out = weights.shape[2]
    for j in range(n_out):
        f_hat[b, j] = 0.0
    for i in range(n_slots):
        if not active[b, i]:
            s[b, i] = 0.0
            d2[b, i] = np.inf
            continue
        dist = 0.0
        for axis in range(dim):
            diff = u[b, axis] - centres[b, i, axis]
            dist += diff * diff
        width = widths[b, i]
        act = np.exp(-dist / (width * width))
        d2[b, i] = dist
        s[b, i] = act
        for j in range(n_out):
            w = weights[b, i, j]
            f_hat[b, j] += act * w
            weights[b, i, j] = w * decay + act * (step * e_v[b, j])


@numba.njit(cache=True)
def network_step(
    u: np.ndarray, e_v: np.ndarray, net: tuple, step: float, decay: float, out: tuple
) -> None:
    """F̂ = Ŵᵀ S(u) with the weights before the step, then Ŵ ← decay Ŵ + step S(u) e_vᵀ.

    S_i = exp(−‖u − θ_i‖² / σ_i²) (8); ``step`` = dt · rate, ``decay`` = 1 − step ϱ (63).
    ``net`` = (centres, widths, active, weights); ``out`` = (f_hat, s, d2), written.
    """
    centres, widths, active, weights = net
    f_hat, s, d2 = out
    for b in range(centres.shape[0]):
        _run_step(b, u, centres, widths, active, weights, e_v, step, decay, f_hat, s, d2)


@numba.njit(cache=True)
def torque_step(arm: tuple, law: tuple, net: tuple, step: float, decay: float, out: tuple) -> None:
    """The whole law (61)–(63) for B runs of n joints: e_p = q_r − q, α = q̇_r + K_p e_p,
    e_v = α − q̇ (as ė_p + K_p e_p), α̇ = q̈_r + K_p ė_p, u = normalized [q, q̇, α, α̇] of the
    k ``nn_joints`` (B, 4 k), the network step, and τ = F̂ + K_v e_v − τ_e (B, n).

    ``arm`` = (q, q̇, q_r, q̇_r, q̈_r, τ_e); ``law`` = (gains, nn_joints, bounds); ``net`` the
    node slots; ``out`` = (τ, e_v, u, f_hat, s, d2), all written."""
    q, dq, q_r, dq_r, ddq_r, tau_e = arm
    gains, nn_joints, bounds = law
    centres, widths, active, weights = net
    tau, e_v, u, f_hat, s, d2 = out
    kp, kv = gains[KP], gains[KV]
    z_low, z_high = bounds[LOW], bounds[HIGH]
    n_runs, n = q.shape
    k = nn_joints.size
    for b in range(n_runs):
        for i in range(n):
            e_p = q_r[b, i] - q[b, i]
            e_v[b, i] = (dq_r[b, i] - dq[b, i]) + kp[i] * e_p
        for c in range(k):
            i = nn_joints[c]
            e_p = q_r[b, i] - q[b, i]
            z = (q[b, i], dq[b, i], dq_r[b, i] + kp[i] * e_p,
                 ddq_r[b, i] + kp[i] * (dq_r[b, i] - dq[b, i]))  # fmt: skip
            for quantity in range(4):
                axis = quantity * k + c
                u[b, axis] = (z[quantity] - z_low[axis]) / (z_high[axis] - z_low[axis])
        _run_step(b, u, centres, widths, active, weights, e_v, step, decay, f_hat, s, d2)
        for i in range(n):
            tau[b, i] = f_hat[b, i] + kv[i] * e_v[b, i] - tau_e[b, i]


@numba.njit(cache=True)
def joint_torque_step(
    arm: tuple, law: tuple, net: tuple, step: float, decay: float, out: tuple
) -> None:
    """``torque_step`` with one network per joint: network c of run b (row r = b k + c) reads
    u = normalized [q_i, q̇_i, α_i, α̇_i] of joint i = ``nn_joints[c]`` in its own box and
    learns from e_v,i alone; F̂_i is its output, F̂ = 0 on the joints without a network.

    Row r computes what a one-joint ``torque_step`` of joint i computes for F̂_i, to the bit."""
    q, dq, q_r, dq_r, ddq_r, tau_e = arm
    gains, nn_joints, bounds = law
    centres, widths, active, weights = net
    tau, e_v, u, f_hat, s, d2, e_net, f_net = out
    kp, kv = gains[KP], gains[KV]
    z_low, z_high = bounds[LOW], bounds[HIGH]
    n_runs, n = q.shape
    k = nn_joints.size
    for b in range(n_runs):
        for i in range(n):
            e_p = q_r[b, i] - q[b, i]
            e_v[b, i] = (dq_r[b, i] - dq[b, i]) + kp[i] * e_p
            f_hat[b, i] = 0.0
        for c in range(k):
            i = nn_joints[c]
            r = b * k + c
            e_p = q_r[b, i] - q[b, i]
            z = (q[b, i], dq[b, i], dq_r[b, i] + kp[i] * e_p,
                 ddq_r[b, i] + kp[i] * (dq_r[b, i] - dq[b, i]))  # fmt: skip
            for quantity in range(4):
                u[r, quantity] = (z[quantity] - z_low[c, quantity]) / (
                    z_high[c, quantity] - z_low[c, quantity]
                )
            e_net[r, 0] = e_v[b, i]
            _run_step(r, u, centres, widths, active, weights, e_net, step, decay, f_net, s, d2)
            f_hat[b, i] = f_net[r, 0]
        for i in range(n):
            tau[b, i] = f_hat[b, i] + kv[i] * e_v[b, i] - tau_e[b, i]


@numba.njit(cache=True)
def joint_adapt_step(
    arm: tuple, law: tuple, net: tuple, step: float, decay: float, out: tuple, dt: float,
    window: np.ndarray, counters: np.ndarray, rule: np.ndarray,
) -> None:  # fmt: skip
    """``joint_torque_step`` followed by ``adapt`` on every network row, in one pass per row:
    the pruning (75) of a node is decided right after its network step (it reads only that
    node's activation and window), then the adding (13)–(16) of the row runs on the nodes left.
    Every node and row computes what the two kernels in sequence compute, to the bit."""
    q, dq, q_r, dq_r, ddq_r, tau_e = arm
    gains, nn_joints, bounds = law
    centres, widths, active, weights = net
    tau, e_v, u, f_hat, s, d2, e_net, f_net = out
    kp, kv = gains[KP], gains[KV]
    z_low, z_high = bounds[LOW], bounds[HIGH]
    window_max, window_age = window[MAX], window[AGE]
    pruned, count = counters[PRUNED], counters[COUNT]
    due = rule[WINDOW_S] * (1.0 - 1e-9)  # as in ``prune``
    threshold, repeat = rule[PRUNE_THRESHOLD], rule[REPEAT] != 0.0
    n_runs, n = q.shape
    k = nn_joints.size
    n_slots = centres.shape[1]
    taken = np.zeros(n_slots, dtype=np.bool_)
    delta = np.empty(4)
    for b in range(n_runs):
        for i in range(n):
            e_p = q_r[b, i] - q[b, i]
            e_v[b, i] = (dq_r[b, i] - dq[b, i]) + kp[i] * e_p
            f_hat[b, i] = 0.0
        for c in range(k):
            i = nn_joints[c]
            r = b * k + c
            e_p = q_r[b, i] - q[b, i]
            z = (q[b, i], dq[b, i], dq_r[b, i] + kp[i] * e_p,
                 ddq_r[b, i] + kp[i] * (dq_r[b, i] - dq[b, i]))  # fmt: skip
            for quantity in range(4):
                u[r, quantity] = (z[quantity] - z_low[c, quantity]) / (
                    z_high[c, quantity] - z_low[c, quantity]
                )
            e = e_v[b, i]
            e_net[r, 0] = e
            grow = step * e
            acc = 0.0
            for slot in range(n_slots):
                if not active[r, slot]:
                    s[r, slot] = 0.0
                    d2[r, slot] = np.inf
                    continue
                dist = 0.0
                for axis in range(4):
                    diff = u[r, axis] - centres[r, slot, axis]
                    dist += diff * diff
                width = widths[r, slot]
                act = np.exp(-dist / (width * width))
                d2[r, slot] = dist
                s[r, slot] = act
                w = weights[r, slot, 0]
                acc += act * w
                weights[r, slot, 0] = w * decay + act * grow
                # (75) for this node, as ``prune`` decides it after the step
                if act > window_max[r, slot]:
                    window_max[r, slot] = act
                window_age[r, slot] += dt
                if window_age[r, slot] < due:
                    continue
                if window_max[r, slot] < threshold:
                    active[r, slot] = False
                    weights[r, slot, 0] = 0.0
                    pruned[r] += 1
                    count[r] -= 1
                    window_age[r, slot] = 0.0
                else:
                    window_age[r, slot] = 0.0 if repeat else -np.inf
                window_max[r, slot] = 0.0
            f_net[r, 0] = acc
            f_hat[b, i] = acc
            _add_row(r, u, d2, centres, widths, active, weights, window_max, window_age,
                     counters[ADDED], counters[REFUSED], count, int(rule[N_CLOSEST]),
                     rule[ADD_THRESHOLD], rule[GAMMA], rule[WIDTH0], delta, taken)  # fmt: skip
        for i in range(n):
            tau[b, i] = f_hat[b, i] + kv[i] * e_v[b, i] - tau_e[b, i]


@numba.njit(cache=True)
def adapt(
    u: np.ndarray, s: np.ndarray, d2: np.ndarray, dt: float, net: tuple,
    window: np.ndarray, counters: np.ndarray, rule: np.ndarray,
) -> None:  # fmt: skip
    """PRBFNN's structure step after a network step of dt [s] with activations s and squared
    distances d2: ``prune`` (75), then ``add`` (13)–(16), on ``net`` = (centres, widths,
    active, weights), ``window``, ``counters`` and the parameters ``rule`` (module doc)."""
    centres, widths, active, weights = net
    prune(s, dt, active, weights, window[MAX], window[AGE], counters[PRUNED], counters[COUNT],
          rule[WINDOW_S], rule[PRUNE_THRESHOLD], rule[REPEAT] != 0.0)  # fmt: skip
    add(u, d2, centres, widths, active, weights, window[MAX], window[AGE], counters[ADDED],
        counters[REFUSED], counters[COUNT], int(rule[N_CLOSEST]), rule[ADD_THRESHOLD],
        rule[GAMMA], rule[WIDTH0])  # fmt: skip


@numba.njit(cache=True)
def prune(
    s: np.ndarray, dt: float, active: np.ndarray, weights: np.ndarray, window_max: np.ndarray,
    window_age: np.ndarray, nodes_pruned: np.ndarray, count: np.ndarray,
    window_s: float, threshold: float, repeat: bool,
) -> None:  # fmt: skip
    """Rule (75) after a step of dt [s] with activations s: a node whose window (``window_s``
    [s] of its age) ends with its maximum activation below ``threshold`` is discarded (slot
    freed, weights zeroed); one that reached it starts a new window (``repeat``) or is kept for
    good (age −inf). ``count`` (B,) int: active nodes, kept current."""
    n_runs, n_slots = active.shape
    due = window_s * (1.0 - 1e-9)
    for b in range(n_runs):
        for i in range(n_slots):
            if not active[b, i]:
                continue
            if s[b, i] > window_max[b, i]:
                window_max[b, i] = s[b, i]
            window_age[b, i] += dt
            if window_age[b, i] < due:
                continue
            if window_max[b, i] < threshold:
                active[b, i] = False
                weights[b, i, :] = 0.0
                nodes_pruned[b] += 1
                count[b] -= 1
                window_age[b, i] = 0.0
            else:
                window_age[b, i] = 0.0 if repeat else -np.inf
            window_max[b, i] = 0.0


@numba.njit(cache=True)
def add(
    u: np.ndarray, d2: np.ndarray, centres: np.ndarray, widths: np.ndarray, active: np.ndarray,
    weights: np.ndarray, window_max: np.ndarray, window_age: np.ndarray,
    nodes_added: np.ndarray, adds_refused: np.ndarray, count: np.ndarray,
    n_closest: int, threshold: float, gamma: float, width0: float,
) -> None:  # fmt: skip
    """Rules (13)–(16) for the input u, with this step's squared distances d2 (of the nodes
    active now): Δ̄ = mean of the ``n_closest`` nearest centres (14); if ‖u − Δ̄‖ > ``threshold``
    (15) (or no node is left), one node at θ_e = Δ̄ + γ (u − Δ̄) (13) with the nearest node's
    width (``width0`` if none) and zero weights (16) in the first free slot, or ``adds_refused``
    counts it."""
    n_runs, n_slots, dim = centres.shape
    delta = np.empty(dim)
    taken = np.zeros(n_slots, dtype=np.bool_)
    for b in range(n_runs):
        _add_row(b, u, d2, centres, widths, active, weights, window_max, window_age,
                 nodes_added, adds_refused, count, n_closest, threshold, gamma, width0, delta,
                 taken)  # fmt: skip


@numba.njit(cache=True)
def _add_row(
    b: int, u: np.ndarray, d2: np.ndarray, centres: np.ndarray, widths: np.ndarray,
    active: np.ndarray, weights: np.ndarray, window_max: np.ndarray, window_age: np.ndarray,
    nodes_added: np.ndarray, adds_refused: np.ndarray, count: np.ndarray,
    n_closest: int, threshold: float, gamma: float, width0: float,
    delta: np.ndarray, taken: np.ndarray,
) -> None:  # fmt: skip
    """``add`` for run (row) b; ``delta`` (L,) and ``taken`` (N,) are scratch."""
    n_slots, dim = centres.shape[1:]
    nearest = -1
    best = np.inf
    for i in range(n_slots):
        if active[b, i] and d2[b, i] < best:
            nearest, best = i, d2[b, i]
    if nearest < 0:
        delta[:] = u[b]
    elif n_closest == 1:
        delta[:] = centres[b, nearest]
    else:  # the mean of the m' nearest (fewer if fewer nodes are active)
        taken[:] = False
        delta[:] = 0.0
        found = 0
        for _ in range(min(n_closest, n_slots)):
            pick = -1
            best = np.inf
            for i in range(n_slots):
                if active[b, i] and not taken[i] and d2[b, i] < best:
                    pick, best = i, d2[b, i]
            if pick < 0:
                break
            taken[pick] = True
            delta += centres[b, pick]
            found += 1
        delta /= found
    dist = 0.0
    for axis in range(dim):
        diff = u[b, axis] - delta[axis]
        dist += diff * diff
    if nearest >= 0 and not np.sqrt(dist) > threshold:
        return
    slot = -1
    for i in range(n_slots):
        if not active[b, i]:
            slot = i
            break
    if slot < 0:
        adds_refused[b] += 1
        return
    for axis in range(dim):
        centres[b, slot, axis] = delta[axis] + gamma * (u[b, axis] - delta[axis])
    widths[b, slot] = widths[b, nearest] if nearest >= 0 else width0
    weights[b, slot, :] = 0.0
    active[b, slot] = True
    window_max[b, slot] = 0.0
    window_age[b, slot] = 0.0
    nodes_added[b] += 1
    count[b] += 1
