#!/usr/bin/env python3
# @@HEADER@@
#
# Run it as the Robotarium runs a submission: `python3 main.py` shows the
# arena and paces itself at the testbed's 0.033 s per step. For a quick
# check: `python3 main.py --headless` (no figure, not paced);
# `--record FILE` also writes every step's poses as CSV
# (step,t,robot,x,y,theta), which `formctl run` with the same scenario and
# `--set simulation.output_interval=0.033` reproduces step by step.
#
# Each step, every robot computes the formation law from what it measures
# of its own controlled point (the point PROJECTION ahead of its axle) in
# its own local frame: the target, its neighbours, the target's velocity
# (Wang, Li, Xia, Sun, Xie; formctl's formctl-core, line for line). The
# commands pass the barrier certificate when the scenario has one (its own
# quadratic program, solved with cvxopt), go through the Robotarium's
# single-integrator-to-unicycle map, and are limited a margin below the
# robots' actuator limits, so the simulator never has to clip them.
#
# It imports numpy, cvxopt (with a barrier) and rps.robotarium, the
# libraries the testbed runs, and works with both simulators: rps version 2
# (the current one) and robotarium_python_simulator 0.0.0 on PyPI.

import sys

import numpy as np
import rps.robotarium as robotarium

# @@SCENARIO@@

TWO_PI = 2.0 * np.pi


def wrap_to_two_pi(x):
    """x reduced to [0, 2 pi)."""
    if 0.0 <= x < TWO_PI:
        return x
    r = x - TWO_PI * np.floor(x / TWO_PI)
    return r if 0.0 <= r < TWO_PI else 0.0


def wrap_to_pi(x):
    """x reduced to (-pi, pi]."""
    if -np.pi < x <= np.pi:
        return x
    r = wrap_to_two_pi(x + np.pi) - np.pi
    return np.pi if r == -np.pi else r


def wrap_shortest(x):
    """x reduced to [-pi, pi)."""
    if -np.pi <= x < np.pi:
        return x
    r = wrap_to_two_pi(x + np.pi) - np.pi
    return r if r < np.pi else -np.pi


def spacing_error(raw, tracked, d):
    """The spacing error the law uses (controller.angle_error)."""
    if ANGLE_ERROR == "continuous":
        return tracked - d
    if ANGLE_ERROR == "wrapped":
        return raw - d
    return wrap_shortest(raw - d)


def target_state(t):
    """The target's position and velocity at t (global frame)."""
    kind = TARGET["motion"]
    if kind == "static":
        return np.array(TARGET["start"]), np.zeros(2)
    if kind == "linear":
        v = np.array(TARGET["velocity"])
        return np.array(TARGET["start"]) + t * v, v
    if kind == "sine":
        s, a, w = TARGET["speed"], TARGET["amplitude"], TARGET["omega"]
        p = np.array(TARGET["start"]) + np.array([s * t, a * np.sin(w * t)])
        return p, np.array([s, a * w * np.cos(w * t)])
    c, r, w, ph = TARGET["center"], TARGET["radius"], TARGET["omega"], TARGET["phase"]
    ang = ph + w * t
    p = np.array(c) + np.array([r * np.cos(ang), r * np.sin(ang)])
    return p, np.array([-r * w * np.sin(ang), r * w * np.cos(ang)])


class Frame:
    """A robot's local frame: origin at its point, x-axis along the ray from
    the target through it (Phi(alpha_i))."""

    def __init__(self, me, target):
        r = me - target
        rho = np.sqrt(r[0] * r[0] + r[1] * r[1])
        if rho == 0.0:
            raise RuntimeError("a robot's controlled point is on the target")
        self.cos = r[0] / rho
        self.sin = r[1] / rho

    def to_local(self, v):
        return np.array([self.cos * v[0] + self.sin * v[1], -self.sin * v[0] + self.cos * v[1]])

    def to_global(self, v):
        return np.array([self.cos * v[0] - self.sin * v[1], self.sin * v[0] + self.cos * v[1]])


def alphahat(target, neighbour):
    """The angle from the ray target->me to the ray target->neighbour, both
    measured in my frame, in [0, 2 pi)."""
    u = -target
    w = neighbour - target
    return wrap_to_two_pi(np.arctan2(u[0] * w[1] - u[1] * w[0], u[0] * w[0] + u[1] * w[1]))


def raw_readings(points, p0):
    """Every edge's alphahat in [0, 2 pi), each from its robot's frame."""
    out = np.zeros(len(EDGES))
    for i in range(N):
        me = points[i]
        frame = Frame(me, p0)
        target = frame.to_local(p0 - me)
        for k in range(OFFSETS[i], OFFSETS[i + 1]):
            j = EDGES[k][1]
            out[k] = alphahat(target, frame.to_local(points[j] - me))
    return out


def law(points, p0, v0, tracked):
    """Every robot's single-integrator command for its point (global frame,
    as its actuators apply it), from its local measurements; `tracked`
    (each edge's alphahat, kept continuous in time) is updated."""
    u = np.zeros((N, 2))
    for i in range(N):
        me = points[i]
        frame = Frame(me, p0)
        target = frame.to_local(p0 - me)
        target_velocity = frame.to_local(v0)
        total = 0.0
        for k in range(OFFSETS[i], OFFSETS[i + 1]):
            _, j, weight, d = EDGES[k]
            raw = alphahat(target, frame.to_local(points[j] - me))
            tracked[k] = tracked[k] + wrap_to_pi(raw - tracked[k])
            total += weight * np.tanh(spacing_error(raw, tracked[k], d))
        f = C + MU * total
        rho_sq = target[0] * target[0] + target[1] * target[1]
        rho = np.sqrt(rho_sq)
        scale = LAMBDA * rho * f
        local = np.array([scale * GAMMA * (RADII_SQ[i] - rho_sq), scale * MU]) + target_velocity
        if MAX_SPEED is not None:
            n2 = local[0] * local[0] + local[1] * local[1]
            if n2 > MAX_SPEED * MAX_SPEED:
                local = (MAX_SPEED / np.sqrt(n2)) * local
        u[i] = frame.to_global(local)
    return u


def barrier_rows(points, headings):
    """The centralized certificate's rows `(a, b, kind)`, `a . u <= b` over
    the stacked velocities (x then y per robot), as formctl poses them:
    every pair `-2 e . u_i + 2 e . u_j <= gain h^3`, each robot's walls
    `n . u <= 0.4 gain (w - D_s / 2)^3`, and each robot's own limits."""
    ds, gain, arena = BARRIER["radius"], BARRIER["gain"], BARRIER["arena"]
    rows = []
    for i in range(N):
        for j in range(i + 1, N):
            e = points[i] - points[j]
            h = (e[0] * e[0] + e[1] * e[1]) - ds * ds
            a = np.zeros(2 * N)
            a[2 * i:2 * i + 2] = -2.0 * e
            a[2 * j:2 * j + 2] = 2.0 * e
            rows.append((a, gain * (h * h * h), "pair"))
    if arena is not None:
        g = 0.4 * gain
        for i in range(N):
            x, y = points[i]
            for n, w in (((0.0, 1.0), arena[3] - y), ((0.0, -1.0), y - arena[2]),
                         ((1.0, 0.0), arena[1] - x), ((-1.0, 0.0), x - arena[0])):
                a = np.zeros(2 * N)
                a[2 * i:2 * i + 2] = n
                m = w - ds / 2.0
                rows.append((a, g * (m * m * m), "wall"))
    for i in range(N):
        for normal, bound in actuator_rows(headings[i]):
            a = np.zeros(2 * N)
            a[2 * i:2 * i + 2] = normal
            rows.append((a, bound, "actuator"))
    return rows


def local_rows(points, headings, p0, i):
    """Robot i's rows on its own velocity, in its local frame: half of every
    pair with a robot it senses, its walls and its own limits."""
    ds, gain, arena = BARRIER["radius"], BARRIER["gain"], BARRIER["arena"]
    me = points[i]
    frame = Frame(me, p0)
    rows = []
    for j in range(N):
        if j == i:
            continue
        r = frame.to_local(points[j] - me)
        if np.sqrt(r[0] * r[0] + r[1] * r[1]) <= BARRIER["sensing_radius"]:
            h = (r[0] * r[0] + r[1] * r[1]) - ds * ds
            rows.append((2.0 * r, 0.5 * gain * (h * h * h), "pair"))
    if arena is not None:
        g = 0.4 * gain
        x, y = me
        for n, w in (((0.0, 1.0), arena[3] - y), ((0.0, -1.0), y - arena[2]),
                     ((1.0, 0.0), arena[1] - x), ((-1.0, 0.0), x - arena[0])):
            m = w - ds / 2.0
            rows.append((frame.to_local(np.array(n)), g * (m * m * m), "wall"))
    for normal, bound in actuator_rows(headings[i]):
        rows.append((frame.to_local(normal), bound, "actuator"))
    return frame, rows


def actuator_rows(theta):
    """The robot's own limits at heading theta as rows on its point's
    velocity (global frame), each bound shrunk by 1e-9 so that a command on
    a row is left alone by the limits: v = hd . u, omega = n . u with
    hd = (cos, sin), n = (-sin, cos) / PROJECTION."""
    s, c = np.sin(theta), np.cos(theta)
    hd = np.array([c, s])
    n = (1.0 / PROJECTION) * np.array([-s, c])
    keep = 1.0 - 1e-9
    rm = WHEEL_RADIUS * MAX_WHEEL_SPEED
    half = 0.5 * AXLE_LENGTH
    limits = []
    # |v| and |omega| limits the two wheel rows already imply are left out
    # (they would be active only at a degenerate vertex).
    if MAX_LINEAR < rm:
        limits.append((hd, MAX_LINEAR))
    if MAX_ANGULAR < 2.0 * rm / AXLE_LENGTH:
        limits.append((n, MAX_ANGULAR))
    limits += [(hd + half * n, rm), (hd - half * n, rm)]
    rows = []
    for normal, limit in limits:
        rows.append((normal, keep * limit))
        rows.append((-normal, keep * limit))
    return rows


def prune(rows, uhat):
    """Drops rows that cannot be active: with every bound >= 0, u = 0 is
    feasible, so |u*| <= 2 |uhat| and a row with 2 |a| |uhat| < b holds."""
    if any(r[1] < 0.0 for r in rows):
        return rows
    reach = 2.0 * np.sqrt(float(np.dot(uhat, uhat)))
    return [r for r in rows if np.sqrt(float(np.dot(r[0], r[0]))) * reach * (1.0 + 1e-9) >= r[1]]


# formctl's outcome policy (formctl-sim engine/safety/program.rs), step for
# step: solved, polished (stopped short, recovered exactly), failed (its
# iterate used once checked against every row), or unusable; an unusable
# program is classified by a phase-1 test and relaxed: without the actuator
# rows, then soft walls, then soft pairs (a slack per row, weight 1e6 on its
# square); when nothing is usable, every robot stops.
SLACK_SCALE = 1e-3
CHECK_TOLERANCE = 1e-9
PHASE1_TOLERANCE = 1e-6
PHASE1_REGULARISATION = 1e-9
LEVELS = (None, "actuator", "walls", "pairs")
OUTCOME_KEYS = ("steps", "active", "infeasible", "polished", "failed", "actuator", "walls", "pairs", "stopped")


class NonFiniteRow(Exception):
    pass


def soft(level, kind):
    if level == "walls":
        return kind == "wall"
    if level == "pairs":
        return kind != "actuator"
    return False


def dense(uhat, posed):
    """The program over x = (u, t): a row per posed row, a slack column per
    soft row (coefficient -SLACK_SCALE); x0 = (uhat, 0)."""
    n = len(uhat)
    slacks = sum(1 for _, _, s in posed if s)
    a = np.zeros((len(posed), n + slacks))
    col = n
    for k, (row, bound, is_soft) in enumerate(posed):
        a[k, :n] = row
        if is_soft:
            a[k, col] = -SLACK_SCALE
            col += 1
    b = np.array([p[1] for p in posed], dtype=float)
    x0 = np.concatenate([uhat, np.zeros(slacks)])
    return a, b, x0


def sizes(a, b, x0):
    scale = 1.0 + float(np.max(np.abs(x0)))
    return np.sqrt((a * a).sum(axis=1)) * scale + np.abs(b)


def solve_qp(uhat, posed):
    """One program with cvxopt: ("solved", u), ("polished", u),
    ("checked", u, status) or ("unusable", status)."""
    from cvxopt import matrix, solvers

    a, b, x0 = dense(uhat, posed)
    n = len(uhat)
    try:
        sol = solvers.qp(matrix(np.eye(len(x0))), matrix(-x0), matrix(a), matrix(b),
                         options={"show_progress": False, "maxiters": BARRIER["max_iterations"]})
    except (ValueError, ArithmeticError):
        return ("unusable", "error")
    if sol["x"] is None:
        return ("unusable", sol["status"])
    x = np.array(sol["x"]).reshape(len(x0))
    if not np.all(np.isfinite(x)):
        return ("unusable", sol["status"])
    converged = sol["status"] == "optimal"
    refined = polish(a, b, x0, sol)
    if refined is not None:
        return ("solved" if converged else "polished", refined[:n])
    # Not refined: the solver's own point, used only once it is checked
    # against every row.
    if float(np.max((a @ x - b) / sizes(a, b, x0))) <= CHECK_TOLERANCE:
        return ("solved", x[:n]) if converged else ("checked", x[:n], sol["status"])
    return ("unusable", sol["status"])


def infeasible(n, hard):
    """The phase-1 test: min t + (1e-9 / 2) |u|^2 subject to
    a_k . u - |a_k| t <= b_k and t >= -1; infeasible when t* > 1e-6.
    None when the program itself fails."""
    from cvxopt import matrix, solvers

    # A row without coefficients holds or fails whatever the velocities
    # (two robots on one point): settled here, not by the program.
    zero = [r for r in hard if not np.any(r[0])]
    if any(r[1] < 0.0 for r in zero):
        return True
    hard = [r for r in hard if np.any(r[0])]
    if not hard:
        return False
    m = len(hard)
    g = np.zeros((m + 1, n + 1))
    for k, (row, bound, _) in enumerate(hard):
        g[k, :n] = row
        g[k, n] = -np.sqrt(float(np.dot(row, row)))
    g[m, n] = -1.0
    h = np.array([r[1] for r in hard] + [1.0], dtype=float)
    p = np.zeros((n + 1, n + 1))
    p[:n, :n] = PHASE1_REGULARISATION * np.eye(n)
    q = np.zeros(n + 1)
    q[n] = 1.0
    try:
        sol = solvers.qp(matrix(p), matrix(q), matrix(g), matrix(h), options={"show_progress": False})
    except (ValueError, ArithmeticError):
        return None
    if sol["status"] != "optimal":
        return None
    return float(sol["x"][n]) > PHASE1_TOLERANCE


def program(uhat, rows):
    """The cascade on rows violated by uhat: (u, outcome)."""
    rows = prune(rows, uhat)
    out = {"active": True, "infeasible": False, "polished": False, "failed": None, "relaxed": None, "stopped": False}
    kinds = set(r[2] for r in rows)
    for level in LEVELS:
        if (level == "actuator" and "actuator" not in kinds) or (level == "walls" and "wall" not in kinds):
            continue
        posed = [(r[0], r[1], soft(level, r[2])) for r in rows if level is None or r[2] != "actuator"]
        result = solve_qp(uhat, posed)
        if result[0] != "unusable":
            out["polished"] = out["polished"] or result[0] == "polished"
            if result[0] == "checked" and out["failed"] is None:
                out["failed"] = result[2]
            out["relaxed"] = level
            return result[1], out
        verdict = infeasible(len(uhat), [p for p in posed if not p[2]])
        if verdict is True:
            out["infeasible"] = out["infeasible"] or level is None
        elif out["failed"] is None:
            out["failed"] = result[1]
    out["stopped"] = True
    return np.zeros(len(uhat)), out


def polish(a, b, x0, sol):
    """The solver's point refined to the rounding of its active set: from
    the rows whose multiplier exceeds their slack, and when that does not
    end at a KKT point, again from no active row with a larger budget
    (formctl's own refinement, step for step). None when neither ends."""
    rows = len(b)
    z, s = sol["z"], sol["s"]
    if z is not None and s is not None:
        z = np.array(z).reshape(rows)
        s = np.array(s).reshape(rows)
        if np.all(np.isfinite(z)) and np.all(np.isfinite(s)):
            x = refine(a, b, x0, [k for k in range(rows) if z[k] > s[k]], 2 * min(rows, 8) + 1)
            if x is not None:
                return x
    return refine(a, b, x0, [], 4 * min(rows, 32) + 1)


def refine(a, b, x0, active, budget):
    """From the active set: x = x0 - A^T lambda, (A A^T) lambda = A x0 - b;
    then, at most `budget` times, the row with the most negative multiplier
    leaves the set or the most violated other row joins it, until every
    lambda >= 0 and every other row holds to 1e-12 of its scale. None when
    that does not happen."""
    size = sizes(a, b, x0)
    for _ in range(budget):
        aa = a[active].reshape(len(active), len(x0))
        gram = aa @ aa.T
        try:
            np.linalg.cholesky(gram)
            lam = np.linalg.solve(gram, aa @ x0 - b[active])
        except np.linalg.LinAlgError:
            return None
        negative = [k for k in range(len(active)) if not lam[k] >= 0.0]
        if negative:
            del active[min(negative, key=lambda k: lam[k])]
            continue
        x = x0 - aa.T @ lam
        viol = (a @ x - b) / size
        # The active rows hold with equality up to rounding: only the
        # others can join.
        viol[active] = -np.inf
        worst = int(np.argmax(viol))
        if np.isnan(viol[worst]):
            return None
        if not viol[worst] > 1e-12:
            # The equality solve is only as good as its conditioning: the
            # point must hold every row, the active ones too.
            held = float(np.max((a @ x - b) / size)) <= CHECK_TOLERANCE
            return x if held else None
        active.append(worst)
    return None


def merge(total, out):
    total["active"] = total["active"] or out["active"]
    total["infeasible"] = total["infeasible"] or out["infeasible"]
    total["polished"] = total["polished"] or out["polished"]
    total["failed"] = total["failed"] or out["failed"]
    total["stopped"] = total["stopped"] or out["stopped"]
    if out["relaxed"] is not None and (total["relaxed"] is None or LEVELS.index(out["relaxed"]) > LEVELS.index(total["relaxed"])):
        total["relaxed"] = out["relaxed"]


def check_rows(rows, agents):
    for r in rows:
        if not (np.all(np.isfinite(r[0])) and np.isfinite(r[1])):
            raise NonFiniteRow("a %s row of agent(s) %s" % (r[2], agents(r)))


def barrier(points, headings, p0, u):
    """The certificate: the law's commands clipped to the magnitude limit,
    then the closest ones that satisfy every row (unchanged when none is
    violated), by the cascade when a program is hard. Returns (u, outcome)."""
    limit = BARRIER["magnitude_limit"]
    uhat = u.copy()
    for i in range(N):
        norm = np.sqrt(uhat[i, 0] * uhat[i, 0] + uhat[i, 1] * uhat[i, 1])
        if norm > limit:
            uhat[i] = (limit / norm) * uhat[i]
    total = {"active": False, "infeasible": False, "polished": False, "failed": None, "relaxed": None, "stopped": False}
    if BARRIER["kind"] == "centralized":
        flat = uhat.reshape(2 * N)
        rows = barrier_rows(points, headings)
        check_rows(rows, lambda r: " and ".join(str(a) for a in sorted(set(int(k) // 2 + 1 for k in np.nonzero(r[0])[0]))))
        if all(float(np.dot(r[0], flat)) - r[1] <= 0.0 for r in rows):
            return uhat, total
        x, out = program(flat, rows)
        return x.reshape(N, 2), out
    out_u = uhat.copy()
    for i in range(N):
        frame, rows = local_rows(points, headings, p0, i)
        check_rows(rows, lambda r, i=i: str(i + 1))
        own = frame.to_local(uhat[i])
        if all(float(np.dot(r[0], own)) - r[1] <= 0.0 for r in rows):
            continue
        x, out = program(own, rows)
        out_u[i] = frame.to_global(x)
        merge(total, out)
    return out_u, total


def unicycle_command(theta, u):
    """The Robotarium's single-integrator-to-unicycle map, then the robot's
    own limits (each a margin below the testbed's): |v|, |omega|, and both
    wheels scaled together so that the faster is at its limit."""
    s, c = np.sin(theta), np.cos(theta)
    v = c * u[0] + s * u[1]
    omega = (-s * u[0] + c * u[1]) / PROJECTION
    if abs(v) > MAX_LINEAR:
        v = np.copysign(MAX_LINEAR, v)
    if abs(omega) > MAX_ANGULAR:
        omega = np.copysign(MAX_ANGULAR, omega)
    half = 0.5 * omega * AXLE_LENGTH
    right, left = (v + half) / WHEEL_RADIUS, (v - half) / WHEEL_RADIUS
    fastest = max(abs(right), abs(left))
    if fastest > MAX_WHEEL_SPEED:
        k = MAX_WHEEL_SPEED / fastest
        v, omega = v * k, omega * k
    return v, omega


def tally(counts, out):
    counts["steps"] += 1
    for key in ("active", "infeasible", "polished", "stopped"):
        counts[key] += int(out[key])
    counts["failed"] += int(out["failed"] is not None)
    if out["relaxed"] is not None:
        counts[out["relaxed"]] += 1


def controlled_points(poses):
    return np.array([[poses[0, i] + PROJECTION * np.cos(poses[2, i]),
                      poses[1, i] + PROJECTION * np.sin(poses[2, i])] for i in range(N)])


def main(argv):
    headless = "--headless" in argv
    record = argv[argv.index("--record") + 1] if "--record" in argv else None
    kwargs = dict(number_of_robots=N, show_figure=not headless, sim_in_real_time=not headless,
                  initial_conditions=INITIAL_POSES.copy())
    # rps 2 drives the robots to their initial poses unless told to skip it.
    if "skip_initialization" in robotarium.Robotarium.__init__.__code__.co_varnames:
        kwargs["skip_initialization"] = True
    r = robotarium.Robotarium(**kwargs)
    rows = []
    poses = np.array(r.get_poses(), dtype=float)
    tracked = raw_readings(controlled_points(poses), target_state(0.0)[0])
    counts = dict.fromkeys(OUTCOME_KEYS, 0)
    for k in range(ITERATIONS):
        t = k * DT
        if record:
            rows.extend((k, t, i + 1, poses[0, i], poses[1, i], poses[2, i]) for i in range(N))
        points = controlled_points(poses)
        p0, v0 = target_state(t)
        u = law(points, p0, v0, tracked)
        if BARRIER is not None:
            try:
                u, out = barrier(points, poses[2], p0, u)
            except NonFiniteRow as e:
                sys.exit("formctl: the barrier's program at t = %r has a non-finite row: %s" % (t, e))
            tally(counts, out)
        dxu = np.zeros((2, N))
        for i in range(N):
            dxu[0, i], dxu[1, i] = unicycle_command(poses[2, i], u[i])
        r.set_velocities(np.arange(N), dxu)
        r.step()
        poses = np.array(r.get_poses(), dtype=float)
    if record:
        t = ITERATIONS * DT
        rows.extend((ITERATIONS, t, i + 1, poses[0, i], poses[1, i], poses[2, i]) for i in range(N))
        with open(record, "w") as out:
            out.write("step,t,robot,x,y,theta\n")
            for row in rows:
                out.write("%d,%r,%d,%r,%r,%r\n" % (row[0], float(row[1]), row[2], float(row[3]), float(row[4]), float(row[5])))
    if BARRIER is not None:
        # One line, in metrics.json's terms, that tests compare with it.
        print("formctl: barrier " + " ".join("%s=%d" % (key, counts[key]) for key in OUTCOME_KEYS))
    if hasattr(r, "debug"):
        r.debug()
    else:
        r.call_at_scripts_end()


if __name__ == "__main__":
    main(sys.argv[1:])
