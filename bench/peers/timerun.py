"""Run a command N times: median whole-process wall time, median simulation-call time (as the tool
reports it on stderr: `SIMTIME <s>` from the peers' scripts, `simulate <ms> ms` from
`blocksim run --stats`), max RSS (/usr/bin/time -v). Prints one JSON line.
Usage: timerun.py [--discard-stdout] N CMD...; --discard-stdout sends the command's stdout to
/dev/null (opened for writing, never replaced), for commands whose stdout is bulk output."""
import json, re, statistics, subprocess, sys, time
discard = sys.argv[1] == "--discard-stdout"
args = sys.argv[2:] if discard else sys.argv[1:]
n = int(args[0]); cmd = args[1:]
walls, sims, compiles, rss = [], [], [], []
for _ in range(n):
    t = time.perf_counter()
    p = subprocess.run(["/usr/bin/time", "-v"] + cmd, stdout=subprocess.DEVNULL if discard else subprocess.PIPE,
                       stderr=subprocess.PIPE, text=True, stdin=subprocess.DEVNULL)
    walls.append(time.perf_counter() - t)
    err = p.stderr + (p.stdout or "")
    m = re.search(r"SIMTIME ([0-9.eE+-]+)", err)
    b = re.search(r"simulate ([0-9.eE+-]+) ms", err)
    sims.append(float(m.group(1)) if m else float(b.group(1)) * 1e-3 if b else float("nan"))
    c = re.search(r"compile ([0-9.eE+-]+) ms", err); compiles.append(float(c.group(1)) * 1e-3 if c else float("nan"))
    rss.append(int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", err).group(1)))
    if p.returncode != 0: print(err[-2000:], file=sys.stderr)
print(json.dumps({"wall": statistics.median(walls), "sim": statistics.median(sims), "compile": statistics.median(compiles), "rss_kb": max(rss), "runs": n, "rc": p.returncode}))
