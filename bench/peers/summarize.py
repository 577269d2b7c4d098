"""results/timings.jsonl + CSVs -> results/summary.csv, results/summary.md, results/work_precision.svg"""
import json, os
from compare import errors
rows = []
for line in open("results/timings.jsonl"):
    r = json.loads(line); t = r["t"]
    if r["tool"].startswith("harness"):
        rows.append((r["tool"], r["tol"], None, None, t["wall"], None, t["rss_kb"] / 1024)); continue
    if t.get("rc", 1) != 0 or not os.path.exists(r["csv"]):
        rows.append((r["tool"], r["tol"], None, None, None, None, None)); continue
    try: e2, eref = errors(r["csv"])
    except SystemExit as ex: e2 = eref = None; print(ex)
    rows.append((r["tool"], r["tol"], e2, eref, t["wall"], t["sim"], t["rss_kb"] / 1024))
f = lambda v, s: "n/a" if v is None else s % v
with open("results/summary.csv", "w") as o:
    o.write("tool,tol,err_N2,err_ref,wall_s,sim_s,maxrss_MiB\n")
    for r in rows: o.write(",".join(str(x) for x in r) + "\n")
with open("results/summary.md", "w") as o:
    o.write("| tool (solver) | rtol | max err vs N2 | max err vs ref | wall (process) s | simulation s | max RSS MiB |\n|---|---|---|---|---|---|---|\n")
    for r in rows:
        o.write(f"| {r[0]} | {r[1]} | {f(r[2],'%.2e')} | {f(r[3],'%.2e')} | {f(r[4],'%.3f')} | {f(r[5],'%.4f')} | {f(r[6],'%.0f')} |\n")
# Each peer row against the fastest blocksim row that is at least as accurate on both measures.
ours = [r for r in rows if r[0].startswith("blocksim") and r[3] is not None]
with open("results/summary.md", "a") as o:
    o.write("\nAt equal or better accuracy (the fastest blocksim row with both errors <= the peer's):\n\n")
    o.write("| peer (solver) | rtol | blocksim row | process: peer / blocksim | simulation: peer / blocksim |\n|---|---|---|---|---|\n")
    for p in rows:
        if p[0].startswith(("blocksim", "harness")) or p[3] is None:
            continue
        good = [b for b in ours if b[2] <= p[2] and b[3] <= p[3]]
        if not good:
            o.write(f"| {p[0]} | {p[1]} | none as accurate | | |\n"); continue
        b = min(good, key=lambda b: b[4])
        o.write(f"| {p[0]} | {p[1]} | {b[0]} {b[1]} | {p[4] / b[4]:.0f}x | {p[5] / b[5]:.0f}x |\n")
print(open("results/summary.md").read())
import matplotlib; matplotlib.use("Agg"); import matplotlib.pyplot as plt
fig, ax = plt.subplots(1, 2, figsize=(11, 4.5))
for tool in dict.fromkeys(r[0] for r in rows):
    pts = [r for r in rows if r[0] == tool and r[3] is not None]
    if not pts: continue
    for k, (col, lab) in enumerate([(4, "whole process"), (5, "simulation call")]):
        ax[k].loglog([p[col] for p in pts], [max(p[3], 1e-16) for p in pts], "o-", label=tool)
        ax[k].set_xlabel(f"wall time, {lab} [s] (median)"); ax[k].set_ylabel("max |y - y_ref|"); ax[k].grid(True, which="both", alpha=.3)
ax[1].legend(fontsize=8, loc="lower right"); fig.suptitle("Fig. 3 loop, 30 s: work-precision (max |y - y_ref| against wall time, medians)")
fig.tight_layout(); fig.savefig("results/work_precision.svg")
