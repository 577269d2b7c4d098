# Peer comparison (bench/peers): benches/fixtures/fig03_flat.yaml with the steps of the shipped
# diagrams/fig03_rm_dtc_dipdt.yaml (W = 1 at 1 s, Di = 0.5 at 10 s, Do = 0.5 at 20 s), recording y.
# Originally: the Fig. 3 RM-DTC loop of docs/paper.md written flat (no
# subsystems), nominal parameters (28), Td = 0.4. 13 continuous states, 3 transport delays
# (plant dead time Td, setpoint reference model Tm, observer model Tm1).
name: Fig. 3 flat (benchmark)
params:
  Ks: 1
  Km: 1
  Td: 0.4
  Tm: Td
  Tm1: Td
  Tm2: Td
  Tc: 0.8
  To: 0.8
  Tfd: Tm/2
  KP: 1/(Tc^2*Km)
  KD: 2/(Tc*Km)
  Kp: 0.0791/(Km*Td^2)
  Kd: 0.4612/(Km*Td)
  tau: Tm2/To
  b1: 4*To + Tm2
  b2: 6*To^2 + 4*To*Tm2 + Tm2^2/2
  alpha0: 4 + 6*tau + 2*tau^2 + tau^3/6
simulation: {stop: 30, rtol: 1e-6}
blocks:
  w:     {type: step, time: 1, final: 1}
  d_i:   {type: step, time: 10, final: 0.5}
  d_o:   {type: step, time: 20, final: 0.5}
  # plant: y = Ks e^(-Td s)/s^2 (u + d_i) + d_o
  u_in:  {type: sum, signs: "++", in: [u, d_i]}
  dead:  {type: transport_delay, delay: Td, in: [u_in]}
  plant: {type: transfer_fcn, tf: "Ks/s^2", in: [dead]}
  y:     {type: sum, signs: "++", in: [plant, d_o]}
  # setpoint feedforward: PD loop on the delay-free model Km/s^2
  e_w:   {type: sum, signs: "+-", in: [w, ym]}
  p_w:   {type: gain, gain: KP, in: [e_w]}
  d_w:   {type: gain, gain: KD, in: [vm]}
  u_wf:  {type: sum, signs: "+-", in: [p_w, d_w]}
  km_u:  {type: gain, gain: Km, in: [u_wf]}
  vm:    {type: integrator, in: [km_u]}
  ym:    {type: integrator, in: [vm]}
  y_w:   {type: transport_delay, delay: Tm, in: [ym]}
  # disturbance observer: d_f = Q_i s^2/Km y - Q_i e^(-Tm1 s) u
  obs_y: {type: transfer_fcn, tf: "s^2/(Km*(1 + To*s)^2)", in: [y]}
  u_m1:  {type: transport_delay, delay: Tm1, in: [u]}
  obs_u: {type: transfer_fcn, tf: "1/(1 + To*s)^2", in: [u_m1]}
  d_f:   {type: sum, signs: "+-", in: [obs_y, obs_u]}
  u_if:  {type: transfer_fcn, tf: "(1 + b1*s + b2*s^2)/(1 + To*s)^2", in: [d_f]}
  y_i:   {type: transfer_fcn, tf: "Km*To^3*s*(To*s + alpha0)/(1 + To*s)^2", in: [d_f]}
  # stabilizer
  e_s:   {type: sum, signs: "++-", in: [y_w, y_i, y]}
  u_s:   {type: transfer_fcn, tf: "(Kp + Kd*s)/(1 + Tfd*s)", in: [e_s]}
  u:     {type: sum, signs: "++-", in: [u_wf, u_s, u_if]}
record: [y]
