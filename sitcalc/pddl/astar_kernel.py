"""The compiled (numba) inner loops of the state-space bound (`sitcalc.pddl.astar`): LM-cut of
a state and A* over bit-packed states. Imported only by `astar.search_bound`, and only when
numba is installed (the `search` extra): `sitcalc` imports and runs without it.

Atoms are numbered 0..n-1; two artificial ones follow: `n` holds in every state (the
precondition of an action without one) and `n + 1` is the goal's (added by the goal action,
the last one, whose precondition is the goal's atoms and whose cost is 0). A state is `W`
64-bit words, atom `a` in bit `a % 64` of word `a // 64`.

numba compiles these functions on their first call (seconds) and caches the machine code
where it can (`cache=True`: `__pycache__` beside this file, numba's per-user folder, or
`$NUMBA_CACHE_DIR`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numba
import numpy as np

INF = 1 << 40
# The open list's key of a state: f * DEPTH - g (least f first, then the deepest).
DEPTH = 1 << 20


def _jit(fn: Callable[..., Any]) -> Any:
    """`numba.njit` with an on-disk cache when one can be placed, without it otherwise."""
    try:
        return numba.njit(cache=True, nogil=True)(fn)
    except RuntimeError:  # pragma: no cover - no writable cache location
        return numba.njit(nogil=True)(fn)


@_jit
def _heap_push(keys: Any, vals: Any, size: int, key: int, val: int) -> int:
    """Push (key, val) on the binary min-heap of `size` entries; the new size."""
    i = size
    keys[i] = key
    vals[i] = val
    while i > 0:
        parent = (i - 1) >> 1
        if keys[parent] <= keys[i]:
            break
        keys[parent], keys[i] = keys[i], keys[parent]
        vals[parent], vals[i] = vals[i], vals[parent]
        i = parent
    return size + 1


@_jit
def _heap_pop(keys: Any, vals: Any, size: int) -> int:
    """Remove the least entry (read it at index 0 before); the new size."""
    size -= 1
    keys[0] = keys[size]
    vals[0] = vals[size]
    i = 0
    while True:
        left = 2 * i + 1
        if left >= size:
            break
        child = left
        if left + 1 < size and keys[left + 1] < keys[left]:
            child = left + 1
        if keys[i] <= keys[child]:
            break
        keys[i], keys[child] = keys[child], keys[i]
        vals[i], vals[child] = vals[child], vals[i]
        i = child
    return size


@_jit
def _hmax(state: Any, n: int, pre_ptr: Any, preof_ptr: Any, preof_idx: Any, add_ptr: Any,
          add_idx: Any, cost: Any, hm: Any, count: Any, pcf: Any, head: Any, nxt: Any,
          item: Any) -> int:
    """h^max of every atom from `state` under the action costs `cost`, with each reached
    action's precondition choice (`pcf`: its precondition reached last, one of greatest
    h^max); h^max of the goal atom. Dijkstra over atoms with a bucket per value (Dial):
    the costs are small integers, and no value exceeds the number of actions. `head` has a
    slot per value (-1: empty); `nxt` and `item` hold the buckets' entries."""
    atoms = n + 2
    actions = pre_ptr.shape[0] - 1
    for a in range(atoms):
        hm[a] = INF
    for o in range(actions):
        count[o] = pre_ptr[o + 1] - pre_ptr[o]
        pcf[o] = -1
    entries = 0
    top = 0
    head[0] = -1
    for a in range(n + 1):
        if a == n or (state[a >> 6] >> np.uint64(a & 63)) & np.uint64(1):
            hm[a] = 0
            item[entries] = a
            nxt[entries] = head[0]
            head[0] = entries
            entries += 1
    v = 0
    while v <= top:
        e = head[v]
        if e < 0:
            v += 1
            continue
        head[v] = nxt[e]
        a = item[e]
        if hm[a] != v:
            continue  # reached more cheaply since
        for k in range(preof_ptr[a], preof_ptr[a + 1]):
            o = preof_idx[k]
            count[o] -= 1
            if count[o] == 0:
                pcf[o] = a
                reached = v + cost[o]
                for j in range(add_ptr[o], add_ptr[o + 1]):
                    b = add_idx[j]
                    if reached < hm[b]:
                        hm[b] = reached
                        while top < reached:  # open the buckets up to this value
                            top += 1
                            head[top] = -1
                        item[entries] = b
                        nxt[entries] = head[reached]
                        head[reached] = entries
                        entries += 1
    return hm[n + 1]


@_jit
def _goal_zone(n: int, addof_ptr: Any, addof_idx: Any, cost: Any, pcf: Any, zone: Any,
               stack: Any) -> None:
    """LM-cut's goal zone (`zone` 2, the other atoms 0): backwards from the goal atom over
    zero-cost justification edges."""
    for a in range(n + 2):
        zone[a] = 0
    zone[n + 1] = 2
    top = 1
    stack[0] = n + 1
    while top > 0:
        top -= 1
        b = stack[top]
        for k in range(addof_ptr[b], addof_ptr[b + 1]):
            o = addof_idx[k]
            p = pcf[o]
            if cost[o] == 0 and p >= 0 and zone[p] != 2:
                zone[p] = 2
                stack[top] = p
                top += 1


@_jit
def _cut(state: Any, n: int, preof_ptr: Any, preof_idx: Any, add_ptr: Any, add_idx: Any,
         cost: Any, pcf: Any, zone: Any, stack: Any, incut: Any, out: Any) -> Any:
    """LM-cut's cut, into `out`: the zone before the goal zone (`zone` 1) forwards from the
    state, and the actions from it into the goal zone. An action into the goal zone is in
    the cut and its other effects are not before the zone (as in Fast Downward: a smaller
    cut, still a landmark, since reaching them takes that action). The cut's size and its
    least cost."""
    top = 0
    for a in range(n + 1):
        if a == n or (state[a >> 6] >> np.uint64(a & 63)) & np.uint64(1):
            if zone[a] == 0:
                zone[a] = 1
                stack[top] = a
                top += 1
    cut = 0
    least = INF
    while top > 0:
        top -= 1
        a = stack[top]
        for k in range(preof_ptr[a], preof_ptr[a + 1]):
            o = preof_idx[k]
            if pcf[o] != a:
                continue
            into = False
            for j in range(add_ptr[o], add_ptr[o + 1]):
                if zone[add_idx[j]] == 2:
                    into = True
                    break
            if into:
                if not incut[o]:
                    incut[o] = True
                    out[cut] = o
                    cut += 1
                    least = min(least, cost[o])
                continue
            for j in range(add_ptr[o], add_ptr[o + 1]):
                b = add_idx[j]
                if zone[b] == 0:
                    zone[b] = 1
                    stack[top] = b
                    top += 1
    return cut, least


@_jit
def lmcut(state: Any, n: int, pre_ptr: Any, preof_ptr: Any, preof_idx: Any, add_ptr: Any,
          add_idx: Any, addof_ptr: Any, addof_idx: Any, cost: Any, hm: Any, count: Any,
          pcf: Any, zone: Any, stack: Any, head: Any, incut: Any, hkeys: Any, hvals: Any
          ) -> int:
    """LM-cut of `state` with unit action costs (`INF` for a dead end): h^max's
    justification graph is cut between the atoms reachable from the state and the goal zone
    (atoms that reach the goal atom by zero-cost edges), the cut's least cost is added to the
    value and taken off its actions, until the goal costs nothing (Helmert and Domshlak 2009).
    The other arrays are scratch space of the sizes `search_bound` gives them."""
    actions = pre_ptr.shape[0] - 1
    for o in range(actions - 1):
        cost[o] = 1
    cost[actions - 1] = 0  # the goal action
    value = 0
    goal_cost = _hmax(state, n, pre_ptr, preof_ptr, preof_idx, add_ptr, add_idx, cost, hm,
                      count, pcf, head, hkeys, hvals)
    if goal_cost >= INF:
        return INF
    while goal_cost > 0:
        _goal_zone(n, addof_ptr, addof_idx, cost, pcf, zone, stack)
        cut, least = _cut(state, n, preof_ptr, preof_idx, add_ptr, add_idx, cost, pcf, zone,
                          stack, incut, hvals)
        if cut == 0 or least <= 0:  # pragma: no cover - not for a correct h^max
            return value
        value += least
        for i in range(cut):
            o = hvals[i]
            cost[o] -= least
            incut[o] = False
        goal_cost = _hmax(state, n, pre_ptr, preof_ptr, preof_idx, add_ptr, add_idx, cost,
                          hm, count, pcf, head, hkeys, hvals)
    return value


@_jit
def _holds(state: Any, atoms: Any) -> bool:
    """Whether every atom of the mask `atoms` is in `state`."""
    for w in range(state.shape[0]):
        if state[w] & atoms[w] != atoms[w]:
            return False
    return True


@_jit
def slot(states: Any, table: Any, state: Any) -> Any:
    """The index in `table` where `state` is (its number + 1 there) or would go (0 there)."""
    words = state.shape[0]
    h = np.uint64(1469598103934665603)
    for w in range(words):
        h = (h ^ state[w]) * np.uint64(1099511628211)
        h ^= h >> np.uint64(29)
    mask = np.int64(table.shape[0] - 1)
    i = np.int64(h & np.uint64(mask))
    while True:
        s = table[i] - 1
        if s < 0:
            return i
        same = True
        for w in range(words):
            if states[s, w] != state[w]:
                same = False
                break
        if same:
            return i
        i = (i + 1) & mask


@_jit
def astar_run(meta: Any, budget: int, goal: Any, premask: Any, addmask: Any, delmask: Any,
              n: int, pre_ptr: Any, preof_ptr: Any, preof_idx: Any, add_ptr: Any,
              add_idx: Any, addof_ptr: Any, addof_idx: Any, states: Any, g: Any, hval: Any,
              parent: Any, via: Any, table: Any, okeys: Any, ovals: Any, scratch_i: Any,
              scratch_b: Any, hkeys: Any, hvals: Any, child: Any) -> int:
    """A* with LM-cut on unit costs, resumable. `meta` holds [states, open entries,
    expansions, the goal's g (-1), the greatest least f seen, the goal state]; `hval` each
    state's LM-cut (-1 until it is popped: deferred evaluation), `parent` and `via` its
    predecessor and action on the shortest path found to it. The
    caller puts the first state (number 0) and its open entry there. Expands at most
    `budget` states; returns 0 (budget used up: call again), 1 (a goal state popped: its g
    is the optimum), 2 (the open list ran empty: no plan) or 3 (the arrays may not hold the
    successors of one more expansion: `grow` them and call again). A state reached by a
    shorter path is opened again, so the least f on the open list is a lower bound on the
    plan length even though LM-cut is not consistent."""
    cost, hm, count, pcf, zone, stack, head = (scratch_i[0], scratch_i[1], scratch_i[2],
                                               scratch_i[3], scratch_i[4], scratch_i[5],
                                               scratch_i[6])
    incut = scratch_b
    words = goal.shape[0]
    actions = premask.shape[0]
    depth = np.int64(DEPTH)
    done = 0
    while done < budget:
        size = meta[1]
        if size == 0:
            return 2
        if (meta[0] + actions > states.shape[0] or size + actions > okeys.shape[0]
                or 2 * (meta[0] + actions) > table.shape[0]):
            return 3  # room for every successor of one more expansion: grow the arrays
        key, s = okeys[0], ovals[0]
        meta[1] = _heap_pop(okeys, ovals, size)
        f = key // depth + (1 if key % depth else 0)
        gs = f * depth - key
        if gs > g[s]:
            continue  # a stale entry: reached by a shorter path since
        if hval[s] < 0:  # pushed with its parent's estimate: LM-cut now, once per state
            hval[s] = lmcut(states[s], n, pre_ptr, preof_ptr, preof_idx, add_ptr, add_idx,
                            addof_ptr, addof_idx, cost, hm, count, pcf, zone, stack, head,
                            incut, hkeys, hvals)
            if hval[s] >= INF:
                continue
            if gs + hval[s] > f:
                meta[1] = _heap_push(okeys, ovals, meta[1], (gs + hval[s]) * depth - gs, s)
                continue
        if f > meta[4]:
            meta[4] = f
        if _holds(states[s], goal):
            meta[3] = gs
            meta[5] = s
            return 1
        done += 1
        meta[2] += 1
        for o in range(actions):
            if not _holds(states[s], premask[o]):
                continue
            for w in range(words):
                child[w] = (states[s, w] & ~delmask[o, w]) | addmask[o, w]
            i = slot(states, table, child)
            t = table[i] - 1
            if t >= 0 and g[t] <= gs + 1:
                continue
            if t < 0:
                t = meta[0]
                for w in range(words):
                    states[t, w] = child[w]
                table[i] = t + 1
                meta[0] = t + 1
                hval[t] = -1
            if hval[t] >= INF:
                continue  # a dead end
            g[t] = gs + 1
            parent[t] = s
            via[t] = o
            # LM-cut is evaluated when the state is popped (deferred): until then, the
            # parent's value less one (one step changes the optimum by at most one)
            h = hval[t] if hval[t] >= 0 else max(hval[s] - 1, 0)
            meta[1] = _heap_push(okeys, ovals, meta[1], (gs + 1 + h) * depth - (gs + 1), t)
    return 0


@_jit
def rehash(states: Any, count: int, table: Any) -> None:
    """Put the first `count` states into the empty `table` (a bigger one)."""
    for t in range(count):
        table[slot(states, table, states[t])] = t + 1
