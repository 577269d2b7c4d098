# yaml-language-server: $schema=../schema/blocksim.schema.json
# Fig. 6 of Huba, Vrancic, Bistak (2022), Sec. IV: the 2DOF PID with quadruple real dominant pole
# (QRDP) on the DIPDT plant (1) y = Ks e^(-Td s)/s^2 (u + d_i) + d_o (lib/dipdt_plant.yaml):
#   setpoint prefilter (37): Fp = (c Ti TD s^2 + b Ti s + 1)/(Ti TD s^2 + Ti s + 1)
#   ideal PID (32) with the series filter Q (42):  u = Kc (1 + 1/(s Ti) + s TD) Q(s) (Fp w - y),
#   Q = 1/(T1 s + 1), T1 = 0.271 Te.
# Tuning (35) for the loop delay T = Tm + Te (3) (Te = 0.4 is the filter's equivalent delay):
#   Kc = kappa/(Km T^2), Ti = tau_i T, TD = tau_D T, s_o = (s_o T)/T, with the QRDP constants
#   kappa = 0.12479, tau_i = 10.3232, tau_D = 4.0433, s_o T = -0.41577 (docs/paper.md; the paper
#   prints 0.125, 10.324, 4.043, -0.416), solved from the quadruple-root conditions by the
#   tuning functions qrdp_kc, qrdp_ti, ... (paper/src/lib.rs), not typed in.
# The three prefilters (Km in {0.8, 1, 1.2}: --set Km=0.8):
#   (38) b = c = 0 (default)
#   (39) b = b1 = -1/(Ti s_o) = 0.233, c = c1 = 0:        --set b=b1 --set c=c1
#   (41) b = b2 = -2/(Ti s_o) = 0.466, c = c2 = 1/(Ti TD s_o^2) = 0.1386:  --set b=b2 --set c=c2
#   (the paper prints c2 = 0.150; we use the value (41) gives with the QRDP constants, 0.1386).
# Interpretation: the series filter Q multiplies the whole PID (one transfer function C Q); the
# controller gain uses the model gain Km (the plant gain is Ks = 1).
name: Fig. 6 - 2DOF PID with QRDP tuning, prefilter (37) and series filter (42)
params:
  Ks: 1
  Td: 0.4
  Km: Ks
  Tm: Td
  Te: 0.4
  a: 0                # the plant's internal feedback (44), for the robustness study
  T: Tm + Te          # (3)
  Kc: qrdp_kc(Km, T)  # (35): kappa/(Km T^2)
  Ti: qrdp_ti(T)      # tau_i T
  TD: qrdp_td(T)      # tau_D T
  so: qrdp_so(T)      # (34): (s_o T)/T
  T1: qrdp_t1(Te)     # (42): 0.271 Te
  b1: qrdp_b1()       # (39): -1/(Ti s_o)
  c1: 0
  b2: qrdp_b2()       # (41): -2/(Ti s_o)
  c2: qrdp_c2()       #       1/(Ti TD s_o^2)
  b: 0                # (38)
  c: 0
  w_time: 1
  W: 1
  di_time: 40
  Di: 0
  stop: 60
simulation: {stop: stop, solver: dopri5, rtol: 1e-8, atol: 1e-10, output_step: 0.01}
blocks:
  w:    {type: step, time: w_time, final: W}
  d_i:  {type: step, time: di_time, final: Di}
  zero: {type: constant, value: 0}
  Fp:   {type: transfer_fcn, tf: "(c*Ti*TD*s^2 + b*Ti*s + 1)/(Ti*TD*s^2 + Ti*s + 1)", in: [w]}
  e:    {type: sum, signs: "+-", in: [Fp, plant.y]}
  CQ:   {type: transfer_fcn, tf: "Kc*(1 + 1/(s*Ti) + s*TD)/(T1*s + 1)", in: [e]}
  plant:
    type: subsystem
    file: lib/dipdt_plant.yaml
    params: {Ks: Ks, Td: Td, a: a}
    in: {u: CQ, d_i: d_i, d_o: zero}
record: [w, Fp, plant.y, CQ, d_i]
plot:
  title: "Fig. 6: 2DOF PID (32), (35), (37), (42)"
  panels:
    - {title: "output", signals: [w, Fp, plant.y], xlabel: "t", ylabel: "y"}
    - {title: "controller output", signals: [CQ], xlabel: "t", ylabel: "u"}
