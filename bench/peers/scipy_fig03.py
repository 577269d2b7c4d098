"""Fig. 3 loop in plain scipy: method of steps with scipy's RK45 (the default of solve_ivp; or
--method DOP853 / LSODA, any scipy.integrate OdeSolver with a dense output),
stepped by hand between the breakpoints (step times 1, 10, 20 and their delay images +k*Td) with
max_step = Td. The history is a hand-written interpolation: per accepted step, the state's own
RK45 dense output (quartic), and for the algebraic signal u (which has direct feedthrough and so
is not a state) a degree-4 polynomial through 5 values of u computed at the end of the step from
the state's dense output and the history itself. Delayed lookups stay inside the delayed image of
the current breakpoint interval (left/right limits taken right at jumps).
Usage: scipy_fig03.py [--method RK45] --rtol R --atol A --out f.csv"""
import bisect, time
import numpy as np
import scipy.integrate
from common import *

rtol = arg("--rtol", 1e-6); atol = arg("--atol", 1e-9); out = arg("--out", "scipy.csv")
Method = getattr(scipy.integrate, arg("--method", "RK45"))
a = 1 / To; a2 = a * a


def biquad(n2, n1, n0):  # N(s)/(s+a)^2 in controllable form -> (c1, c2, d)
    return n0 - n2 * a2, n1 - n2 * 2 * a, n2
# rescale the TFs whose denominator is (1+To s)^2 = To^2 (s+a)^2
OY = biquad(1 / (Km * To**2), 0, 0)
CI = biquad(b2 * a2, b1 * a2, a2)
FI = biquad(Km * To**2, Km * To * alpha0, 0)
CS_D = Kd / Tfd; CS_C = Kp - Kd / Tfd

step = lambda t, t0, v: v if t >= t0 else 0.0

# history: per accepted step [t0, t1], the state dense output and a u polynomial
h_t0, h_t1, h_sol, h_u = [], [], [], []
NODES = np.linspace(0, 1, 5)
lo_hi = [0.0, 0.0]  # the delayed image of the current breakpoint interval


def hist_index(s):
    i = bisect.bisect_right(h_t0, s) - 1
    lo, hi = lo_hi; eps = 1e-12 * max(1, abs(s))
    while i + 1 < len(h_t0) and h_t1[i] <= lo + eps: i += 1
    while i > 0 and h_t0[i] >= hi - eps: i -= 1
    return i


def delayed(s):  # (u(s), ym(s)) for s = t - Td
    if s < 0 or not h_t0: return 0.0, 0.0
    i = hist_index(s)
    t0, t1 = h_t0[i], h_t1[i]
    x = h_sol[i](min(max(s, t0), t1))
    return np.polyval(h_u[i], (s - t0) / (t1 - t0)), x[3]


def signals(t, x):
    u_d, ym_d = delayed(t - Td)
    # states: 0,1 plant; 2 vm, 3 ym; 4,5 obs_y; 6,7 obs_u; 8,9 C_i; 10,11 F_i; 12 C_s
    y = x[0] + step(t, DO_T, DO)
    obs_y = OY[0] * x[4] + OY[1] * x[5] + OY[2] * y
    d_f = obs_y - a2 * x[6]
    u_if = CI[0] * x[8] + CI[1] * x[9] + CI[2] * d_f
    y_i = FI[0] * x[10] + FI[1] * x[11] + FI[2] * d_f
    e_s = ym_d + y_i - y
    u_s = CS_D * e_s + CS_C * x[12]
    u_wf = KP * (step(t, W_T, W) - x[3]) - KD * x[2]
    u = u_wf + u_s - u_if
    return u, u_d, y, d_f, e_s, u_wf


def rhs(t, x):
    u, u_d, y, d_f, e_s, u_wf = signals(t, x)
    dead = u_d + step(t - Td, DI_T, DI)
    return np.array([x[1], Ks * dead, Km * u_wf, x[2],
                     x[5], -a2 * x[4] - 2 * a * x[5] + y,
                     x[7], -a2 * x[6] - 2 * a * x[7] + u_d,
                     x[9], -a2 * x[8] - 2 * a * x[9] + d_f,
                     x[11], -a2 * x[10] - 2 * a * x[11] + d_f,
                     (e_s - x[12]) / Tfd])


def breakpoints():
    bps = {0.0, STOP}
    for t0 in (W_T, DI_T, DO_T):
        k = 0
        while t0 + k * Td < STOP:
            bps.add(round(t0 + k * Td, 12)); k += 1
    return sorted(bps)


def simulate():
    x = np.zeros(13); bps = breakpoints(); nfev = 0
    for a_, b_ in zip(bps[:-1], bps[1:]):
        lo_hi[:] = [a_ - Td, b_ - Td]
        solver = Method(rhs, a_, x, b_, max_step=Td, rtol=rtol, atol=atol)
        while solver.status == "running":
            solver.step()
            t0, t1 = solver.t_old, solver.t
            sol = solver.dense_output()
            # u at 5 nodes of the step: the current interval's own limits apply
            us = [signals(t0 + c * (t1 - t0), sol(t0 + c * (t1 - t0)))[0] for c in NODES]
            h_t0.append(t0); h_t1.append(t1); h_sol.append(sol)
            h_u.append(np.polyfit(NODES, us, 4))
        nfev += solver.nfev
        x = solver.y
    return nfev


def sample():
    y = np.empty(len(GRID))
    for k, t in enumerate(GRID):
        i = min(bisect.bisect_right(h_t0, t) - 1, len(h_t0) - 1)
        y[k] = h_sol[i](t)[0] + step(t, DO_T, DO)
    return y


if __name__ == "__main__":
    c = time.perf_counter(); nfev = simulate(); y = sample(); report(time.perf_counter() - c)
    print(f"steps {len(h_t0)} nfev {nfev}", file=sys.stderr)
    write_csv(out, GRID, y)
