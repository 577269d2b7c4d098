"""N independent copies of the Fig. 3 loop (fig03_peers.yaml as a subsystem) in one diagram, each
with its own Tc (0.8 + k 1e-4: the same breakpoints, distinct signals), recording every y.
Usage: gen_copies.py N OUT.yaml  (OUT next to fig03_peers.yaml)"""
import sys
n, out = int(sys.argv[1]), sys.argv[2]
with open(out, "w") as f:
    f.write(f"name: {n} copies of the Fig. 3 loop\nsimulation: {{stop: 30, rtol: 1e-6, atol: 1e-9}}\nblocks:\n")
    for k in range(n):
        f.write(f"  c{k}: {{type: subsystem, file: fig03_peers.yaml, params: {{Tc: {0.8 + k * 1e-4!r}}}}}\n")
    f.write("record: [" + ", ".join(f"c{k}/y" for k in range(n)) + "]\n")
