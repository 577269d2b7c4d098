# yaml-language-server: $schema=../../schema/blocksim.schema.json
# Robustness study of Sec. IV-B (Fig. 7, 8): the 2DOF PID of Fig. 6 (../fig06_pid_2dof.yaml) on the
# plant (44) y = e^(-0.4 s)/(s (s + a)) u, with uniform measurement noise in [-noise, noise)
# added to the output the controller sees.
# Why a variant: the shipped fig06 file fixes the plant's `a` to 0 and has no noise source; this
# file is fig06 with those two additions (same blocks otherwise, the shipped lib/ plant), and it
# takes the QRDP tuning from the paper's tuning rules (qrdp_kc, ... of paper/src/lib.rs)
# instead of printed constants.
#   PID (32) with series filter (42): u = Kc (1 + 1/(s Ti) + s TD)/(T1 s + 1) (Fp w - y_meas)
#   prefilter (37); (b, c) = (0, 0) (38), (b1, c1) (39), (b2, c2) (41): --set b=b1 --set c=c1 ...
#   tuning (35) for T = Tm + Te, Te = 0.4.
# The noise: a new uniform value every noise_Ts seconds (Simulink's Uniform Random Number block,
# default sample time 0.1), from `seed` (a sweep passes --seeds K as seed = 0..K-1).
# Run: blocksim run diagrams/study/pid_2dof_noise.yaml --set a=-0.2 --set b=b2 --set c=c2
name: Robustness study - 2DOF PID (Fig. 6) on the plant (44) with measurement noise
params:
  Ks: 1
  Td: 0.4
  a: 0               # (44): a in [-0.2, 0.2]
  Km: Ks
  Tm: Td
  Te: 0.4
  T: Tm + Te         # (3)
  Kc: qrdp_kc(Km, T) # (35)
  Ti: qrdp_ti(T)
  TD: qrdp_td(T)
  T1: qrdp_t1(Te)    # (42)
  b1: qrdp_b1()      # (39)
  c1: 0
  b2: qrdp_b2()      # (41)
  c2: qrdp_c2()
  b: 0               # (38)
  c: 0
  noise: 0.001       # measurement noise amplitude
  noise_Ts: 0.1
  seed: 0
  w_time: 1
  W: 1
  stop: 40
simulation: {stop: stop, solver: dopri5, rtol: 1e-8, atol: 1e-10, output_step: 0.01}
blocks:
  w:     {type: step, time: w_time, final: W}
  zero:  {type: constant, value: 0}
  n:     {type: uniform_noise, min: -noise, max: noise, seed: seed, sample_time: noise_Ts}
  y_meas: {type: sum, signs: "++", in: [plant.y, n]}
  Fp:    {type: transfer_fcn, tf: "(c*Ti*TD*s^2 + b*Ti*s + 1)/(Ti*TD*s^2 + Ti*s + 1)", in: [w]}
  e:     {type: sum, signs: "+-", in: [Fp, y_meas]}
  CQ:    {type: transfer_fcn, tf: "Kc*(1 + 1/(s*Ti) + s*TD)/(T1*s + 1)", in: [e]}
  plant:
    type: subsystem
    file: ../lib/dipdt_plant.yaml
    params: {Ks: Ks, Td: Td, a: a}
    in: {u: CQ, d_i: zero, d_o: zero}
record: [w, plant.y, y_meas, CQ]
