//! The TOM1A physics model: a virtual thermo-opto-mechanical plant.
//!
//! Inputs are percentages, clamped to `[0, 100]` as the rig's drivers do: `bulb` (heat and
//! light), `fan` (cooling, the disturbance) and `led` (light only). Outputs are the three
//! sensor readings: temperature (pt1000, °C), light intensity (% of full scale) and fan speed
//! (rpm).
//!
//! # Equations
//!
//! With `u_d(t) = bulb(t - Td)` (dead time, a ring buffer on the bulb power at the internal
//! step), `n` the fan speed and `Ta` the ambient temperature:
//!
//! ```text
//! temperature  T   = Ta + θ1 + θ2
//! fast mode    θ1' = Ks·u_d − a(n)·θ1               radiation + conduction to the sensor
//! fan cooling  a(n) = a0 + a_fan·n/n_max             heat loss grows with the fan speed
//! slow mode    θ2' = (Kc·u_d − θ2)/Tc                convection: the enclosure warms slowly
//! fan          n'  = (n_max·fan/100 − n)/T_fan       first order, % → rpm
//! light        L'  = (L_amb + kb·bulb + kl·led − L)/T_L   fast first order, no dead time
//! ```
//!
//! Defaults (see [`ModelParams::default`]): `Ta = 25 °C`, `Ks = 0.01 °C/(s·%)`, `Td = 0.3 s`,
//! `a0 = 0.0475 1/s`, `a_fan = 0.05 1/s` so that `a = 0.05 1/s` at the paper's initial fan
//! level of 5 %, `Kc = 0.02 °C/%`, `Tc = 250 s`, `n_max = 6000 rpm`, `T_fan = 0.5 s`,
//! `kb = 0.6`, `kl = 0.4`, `L_amb = 2 %`, `T_L = 0.05 s`. From the bulb the temperature is
//! therefore roughly `Ks e^(-Td s)/(s + a)` (static gain 0.2 °C/%, time constant 20 s, the
//! paper's (48)-(49) with its "neglected internal feedback" `a`) plus a slow mode of gain
//! 0.02 °C/% that keeps drifting for minutes, as the paper describes. The steady state is
//! `Ta + (Ks/a + Kc)·bulb`: 31 °C needs about 27 % bulb, 37 °C about 55 %, 100 % gives about
//! 47 °C. The fan term is bilinear (`a(n)·θ1`): stepping the fan from 5 % to 15 % at 37 °C
//! removes about 0.06 °C/s, the same as 6 % less bulb — the paper's disturbance step.
//!
//! # Measurement
//!
//! Readings are taken at the end of every [`Tom1aModel::advance`]: temperature with Gaussian
//! noise σ = 0.02 °C quantized to 0.01 °C (a pt1000 behind a 16-bit ADC), light σ = 0.1 %
//! quantized to 0.1 %, fan speed σ = 15 rpm quantized to 1 rpm. All noise comes from our own
//! seeded generator ([`crate::rng::Rng`]): the same seed and the same calls give the same
//! numbers everywhere.
//!
//! # Linearization
//!
//! [`ModelParams::jacobian`] linearizes these equations at a state ([`PhysicsState`]), in the
//! internal-delay form: the bulb's dead time stays an exact delay between the applied bulb
//! and `u_d`. With `x = [θ1, θ2, n, L]`, `a* = a(n*)`, `θ1*` at the operating point:
//!
//! ```text
//! δθ1' = Ks·δu_d − a*·δθ1 − (a_fan/n_max)·θ1*·δn
//! δθ2' = (Kc·δu_d − δθ2)/Tc
//! δn'  = ((n_max/100)·δfan − δn)/T_fan
//! δL'  = (kb·δbulb + kl·δled − δL)/T_L
//! δT = δθ1 + δθ2,   δlight = δL (0 while the reading is clamped at 0 or 100 %),   δrpm = δn
//! δu_d(t) = δbulb(t − Td)
//! ```
//!
//! so that from the bulb `T(s)/bulb(s) = e^(-Td s)·(Ks/(s + a*) + Kc/(Tc s + 1))` and from the
//! fan `T(s)/fan(s) = −(a_fan·θ1*/100)/((T_fan s + 1)(s + a*))` (zero for a cold rig:
//! the fan cools only what is warm). Noise and quantization have no slope (they are not
//! linearized), nor have the internal step `h` or the ring buffer that realizes `Td` as
//! `round(Td/h)` steps (exactly `Td` for the defaults); the clamping of the inputs is the
//! caller's (the blocks know their limits).
//!
//! # Integration
//!
//! A fixed internal step `h` (default 1 ms). Each mode is first order with inputs held over
//! the step, so it is discretised exactly (`x ← x·e^(-h/T) + x∞·(1 − e^(-h/T))`); only the
//! coupling through the fan speed is first order in `h`.

use crate::rng::Rng;

/// The model's constants. Every field is documented in the module doc's equations.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelParams {
    /// Ambient temperature `Ta`, °C.
    pub ambient: f64,
    /// Initial temperature, °C; the model starts at the equilibrium that has this temperature
    /// (both thermal modes in their steady-state ratio). `None`: the ambient temperature.
    pub initial_temperature: Option<f64>,
    /// Integrating gain `Ks` of the fast thermal mode, °C/(s·%).
    pub ks: f64,
    /// Heat-loss rate with the fan stopped, 1/s.
    pub a0: f64,
    /// Extra heat-loss rate at full fan speed, 1/s.
    pub a_fan: f64,
    /// Dead time `Td` on the bulb power, s.
    pub dead_time: f64,
    /// Static gain `Kc` of the slow convection mode, °C/%.
    pub slow_gain: f64,
    /// Time constant `Tc` of the slow convection mode, s.
    pub slow_tau: f64,
    /// Fan speed at 100 %, rpm.
    pub fan_max_rpm: f64,
    /// Fan time constant, s.
    pub fan_tau: f64,
    /// Light reading per % of bulb, % of full scale.
    pub light_bulb: f64,
    /// Light reading per % of LED, % of full scale.
    pub light_led: f64,
    /// Ambient light reading, % of full scale.
    pub light_ambient: f64,
    /// Light sensor and filament time constant, s.
    pub light_tau: f64,
    /// Measurement noise on (true) or off (exact, still quantized).
    pub noise: bool,
    /// Temperature noise standard deviation, °C.
    pub temp_noise: f64,
    /// Temperature quantization step, °C.
    pub temp_quantum: f64,
    /// Light noise standard deviation, %.
    pub light_noise: f64,
    /// Light quantization step, %.
    pub light_quantum: f64,
    /// Fan speed noise standard deviation, rpm.
    pub fan_noise: f64,
    /// Fan speed quantization step, rpm.
    pub fan_quantum: f64,
    /// Internal integration step, s.
    pub step: f64,
    /// Noise seed.
    pub seed: u64,
}

impl Default for ModelParams {
    fn default() -> ModelParams {
        ModelParams {
            ambient: 25.0,
            initial_temperature: None,
            ks: 0.01,
            a0: 0.0475,
            a_fan: 0.05,
            dead_time: 0.3,
            slow_gain: 0.02,
            slow_tau: 250.0,
            fan_max_rpm: 6000.0,
            fan_tau: 0.5,
            light_bulb: 0.6,
            light_led: 0.4,
            light_ambient: 2.0,
            light_tau: 0.05,
            noise: true,
            temp_noise: 0.02,
            temp_quantum: 0.01,
            light_noise: 0.1,
            light_quantum: 0.1,
            fan_noise: 15.0,
            fan_quantum: 1.0,
            step: 1e-3,
            seed: 1,
        }
    }
}

impl ModelParams {
    /// Check the constants; the message names the first bad field.
    pub fn validate(&self) -> Result<(), String> {
        let positive = [
            ("ks", self.ks),
            ("slow_tau", self.slow_tau),
            ("fan_max_rpm", self.fan_max_rpm),
            ("fan_tau", self.fan_tau),
            ("light_tau", self.light_tau),
            ("step", self.step),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("model parameter `{name}` must be > 0, got {v}"));
            }
        }
        let non_negative = [
            ("a_fan", self.a_fan),
            ("dead_time", self.dead_time),
            ("slow_gain", self.slow_gain),
            ("temp_noise", self.temp_noise),
            ("temp_quantum", self.temp_quantum),
            ("light_noise", self.light_noise),
            ("light_quantum", self.light_quantum),
            ("fan_noise", self.fan_noise),
            ("fan_quantum", self.fan_quantum),
        ];
        for (name, v) in non_negative {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("model parameter `{name}` must be >= 0, got {v}"));
            }
        }
        if !(self.a0.is_finite() && self.a0 > 0.0) {
            return Err(format!(
                "model parameter `a0` (heat loss with the fan stopped) must be > 0, got {}",
                self.a0
            ));
        }
        for (name, v) in [
            ("ambient", self.ambient),
            ("light_bulb", self.light_bulb),
            ("light_led", self.light_led),
            ("light_ambient", self.light_ambient),
        ] {
            if !v.is_finite() {
                return Err(format!("model parameter `{name}` must be finite, got {v}"));
            }
        }
        if let Some(t0) = self.initial_temperature {
            if !t0.is_finite() {
                return Err(format!("`initial_temperature` must be finite, got {t0}"));
            }
        }
        if self.dead_time / self.step > 1e7 {
            return Err("dead time too long for the internal step (over 10^7 steps)".into());
        }
        Ok(())
    }

    /// Static gain from bulb % to temperature at fan speed `rpm`, °C/%.
    pub fn static_gain(&self, rpm: f64) -> f64 {
        self.ks / self.loss_rate(rpm) + self.slow_gain
    }

    /// The heat-loss rate `a(n)` of the fast mode, 1/s.
    pub fn loss_rate(&self, rpm: f64) -> f64 {
        self.a0 + self.a_fan * (rpm / self.fan_max_rpm).max(0.0)
    }

    /// The state a model starts in: at rest (fan stopped, light at ambient) at its initial
    /// temperature, both thermal modes in their steady-state ratio with the fan stopped.
    pub fn rest_state(&self) -> PhysicsState {
        let rise = self.initial_temperature.map_or(0.0, |t0| t0 - self.ambient);
        self.state_at(rise, 0.0, self.light_ambient)
    }

    /// A state with this temperature rise above ambient, split between the thermal modes in
    /// their steady-state ratio at fan speed `rpm` (an estimate from a temperature reading).
    pub fn state_at(&self, rise: f64, rpm: f64, light: f64) -> PhysicsState {
        let fast = self.ks / self.loss_rate(rpm);
        let total = fast + self.slow_gain;
        PhysicsState {
            theta1: rise * fast / total,
            theta2: rise * self.slow_gain / total,
            rpm,
            light,
        }
    }

    /// The physics linearized at `x` (module doc, "Linearization"). The fan speed never goes
    /// below 0 (its inputs are clamped), so `a(n)` has slope `a_fan/n_max` there.
    pub fn jacobian(&self, x: &PhysicsState) -> Jacobian {
        let a_star = self.loss_rate(x.rpm);
        let dadn = self.a_fan / self.fan_max_rpm;
        let light_slope = if (0.0..=100.0).contains(&x.light) {
            1.0
        } else {
            0.0
        };
        Jacobian {
            a: [
                [-a_star, 0.0, -dadn * x.theta1, 0.0],
                [0.0, -1.0 / self.slow_tau, 0.0, 0.0],
                [0.0, 0.0, -1.0 / self.fan_tau, 0.0],
                [0.0, 0.0, 0.0, -1.0 / self.light_tau],
            ],
            b: [
                [0.0; 3],
                [0.0; 3],
                [0.0, self.fan_max_rpm / (100.0 * self.fan_tau), 0.0],
                [
                    self.light_bulb / self.light_tau,
                    0.0,
                    self.light_led / self.light_tau,
                ],
            ],
            b_delayed: [self.ks, self.slow_gain / self.slow_tau, 0.0, 0.0],
            c: [
                [1.0, 1.0, 0.0, 0.0],
                [0.0, 0.0, 0.0, light_slope],
                [0.0, 0.0, 1.0, 0.0],
            ],
            dead_time: self.dead_time,
        }
    }
}

/// The continuous state of the physics, as the linearization needs it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhysicsState {
    /// Fast thermal mode `θ1`, °C above ambient.
    pub theta1: f64,
    /// Slow thermal mode `θ2`, °C above ambient.
    pub theta2: f64,
    /// Fan speed `n`, rpm.
    pub rpm: f64,
    /// Light `L`, % of full scale.
    pub light: f64,
}

/// The physics linearized at a [`PhysicsState`] (module doc, "Linearization"): states
/// `x = [θ1, θ2, n, L]`, applied inputs `[bulb, fan, led]` (after clamping), the delayed bulb
/// `u_d(t) = bulb(t − dead_time)`, readings `[temperature, light, fan_speed]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Jacobian {
    /// `∂x'/∂x`.
    pub a: [[f64; 4]; 4],
    /// `∂x'/∂[bulb, fan, led]` (the undelayed paths: fan speed and light).
    pub b: [[f64; 3]; 4],
    /// `∂x'/∂u_d`.
    pub b_delayed: [f64; 4],
    /// `∂[temperature, light, fan_speed]/∂x`.
    pub c: [[f64; 4]; 3],
    /// The dead time between the bulb and `u_d`, s.
    pub dead_time: f64,
}

/// Names of the states of [`Jacobian`], in order.
pub const STATE_NAMES: [&str; 4] = ["theta1", "theta2", "fan_rpm", "light"];

/// One set of sensor readings.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Readings {
    /// Temperature, °C.
    pub temperature: f64,
    /// Light intensity, % of full scale.
    pub light: f64,
    /// Fan speed, rpm.
    pub fan_speed: f64,
}

/// The virtual TOM1A. See the module doc for the equations.
#[derive(Clone, Debug)]
pub struct Tom1aModel {
    p: ModelParams,
    theta1: f64,
    theta2: f64,
    rpm: f64,
    light: f64,
    bulb: f64,
    fan: f64,
    led: f64,
    delay: Vec<f64>,
    head: usize,
    steps: u64,
    time: f64,
    e_slow: f64,
    e_fan: f64,
    e_light: f64,
    rng: Rng,
    readings: Readings,
}

fn clamp_percent(v: f64) -> f64 {
    if v.is_nan() {
        0.0
    } else {
        v.clamp(0.0, 100.0)
    }
}

fn quantize(v: f64, q: f64) -> f64 {
    if q > 0.0 {
        (v / q).round() * q
    } else {
        v
    }
}

impl Tom1aModel {
    /// A model at rest (actuators off) at its initial temperature.
    pub fn new(p: ModelParams) -> Result<Tom1aModel, String> {
        p.validate()?;
        let n_delay = (p.dead_time / p.step).round() as usize;
        let h = p.step;
        let rest = p.rest_state();
        let mut m = Tom1aModel {
            theta1: rest.theta1,
            theta2: rest.theta2,
            rpm: rest.rpm,
            light: rest.light,
            bulb: 0.0,
            fan: 0.0,
            led: 0.0,
            delay: vec![0.0; n_delay],
            head: 0,
            steps: 0,
            time: 0.0,
            e_slow: (-h / p.slow_tau).exp(),
            e_fan: (-h / p.fan_tau).exp(),
            e_light: (-h / p.light_tau).exp(),
            rng: Rng::new(p.seed),
            readings: Readings::default(),
            p,
        };
        m.measure();
        Ok(m)
    }

    /// The model's constants.
    pub fn params(&self) -> &ModelParams {
        &self.p
    }

    /// Put the model at the steady state of the given inputs (delay line filled too).
    pub fn settle(&mut self, bulb: f64, fan: f64, led: f64) {
        self.set_inputs(bulb, fan, led);
        self.rpm = self.p.fan_max_rpm * self.fan / 100.0;
        self.theta1 = self.p.ks * self.bulb / self.p.loss_rate(self.rpm);
        self.theta2 = self.p.slow_gain * self.bulb;
        self.light = self.light_target();
        self.delay.iter_mut().for_each(|v| *v = self.bulb);
        self.measure();
    }

    /// Set all three actuators, in % (clamped to `[0, 100]`, NaN as 0).
    pub fn set_inputs(&mut self, bulb: f64, fan: f64, led: f64) {
        self.set_bulb(bulb);
        self.set_fan(fan);
        self.set_led(led);
    }

    /// Bulb, % (clamped to `[0, 100]`, NaN as 0).
    pub fn set_bulb(&mut self, v: f64) {
        self.bulb = clamp_percent(v);
    }

    /// Fan, % (clamped to `[0, 100]`, NaN as 0).
    pub fn set_fan(&mut self, v: f64) {
        self.fan = clamp_percent(v);
    }

    /// LED, % (clamped to `[0, 100]`, NaN as 0).
    pub fn set_led(&mut self, v: f64) {
        self.led = clamp_percent(v);
    }

    /// The actuators as applied: (bulb, fan, led) in %.
    pub fn inputs(&self) -> (f64, f64, f64) {
        (self.bulb, self.fan, self.led)
    }

    /// Model time, s (the sum of every `advance`).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// The true (noise-free) temperature, °C.
    pub fn true_temperature(&self) -> f64 {
        self.p.ambient + self.theta1 + self.theta2
    }

    /// The true fan speed, rpm.
    pub fn true_fan_speed(&self) -> f64 {
        self.rpm
    }

    /// The true light intensity, %.
    pub fn true_light(&self) -> f64 {
        self.light
    }

    /// The continuous state now (for [`ModelParams::jacobian`]).
    pub fn physics_state(&self) -> PhysicsState {
        PhysicsState {
            theta1: self.theta1,
            theta2: self.theta2,
            rpm: self.rpm,
            light: self.light,
        }
    }

    /// The readings taken at the end of the last `advance` (or at construction).
    pub fn readings(&self) -> Readings {
        self.readings
    }

    /// Measured temperature, °C.
    pub fn temperature(&self) -> f64 {
        self.readings.temperature
    }

    /// Measured light, %.
    pub fn light(&self) -> f64 {
        self.readings.light
    }

    /// Measured fan speed, rpm.
    pub fn fan_speed(&self) -> f64 {
        self.readings.fan_speed
    }

    fn light_target(&self) -> f64 {
        self.p.light_ambient + self.p.light_bulb * self.bulb + self.p.light_led * self.led
    }

    /// Advance by `dt` seconds with the actuators held, then take new readings. Non-positive
    /// or non-finite `dt` only takes new readings. Internal steps are counted from the start,
    /// so many small calls and one large call land on the same step grid.
    pub fn advance(&mut self, dt: f64) {
        if dt.is_finite() && dt > 0.0 {
            self.time += dt;
            let h = self.p.step;
            let target = ((self.time / h) + 1e-9).floor();
            let target = if target >= u64::MAX as f64 {
                u64::MAX
            } else {
                target as u64
            };
            // Very long jumps: the actuators are held, so after the dead time the delayed
            // bulb equals the bulb and every mode has an exact solution for any step length.
            let remaining = target.saturating_sub(self.steps);
            let fine = 1_000_000u64.max(2 * self.delay.len() as u64);
            if remaining > fine {
                let jump = remaining - fine;
                self.delay.iter_mut().for_each(|v| *v = self.bulb);
                self.step_exact(jump as f64 * h);
                self.steps += jump;
            }
            while self.steps < target {
                self.step_once();
                self.steps += 1;
            }
        }
        self.measure();
    }

    fn step_once(&mut self) {
        let u_d = if self.delay.is_empty() {
            self.bulb
        } else {
            let v = self.delay[self.head];
            self.delay[self.head] = self.bulb;
            self.head = (self.head + 1) % self.delay.len();
            v
        };
        let h = self.p.step;
        let a = self.p.loss_rate(self.rpm);
        let e1 = (-a * h).exp();
        self.theta1 = self.theta1 * e1 + self.p.ks * u_d / a * (1.0 - e1);
        self.theta2 = self.theta2 * self.e_slow + self.p.slow_gain * u_d * (1.0 - self.e_slow);
        let n_target = self.p.fan_max_rpm * self.fan / 100.0;
        self.rpm = self.rpm * self.e_fan + n_target * (1.0 - self.e_fan);
        self.light = self.light * self.e_light + self.light_target() * (1.0 - self.e_light);
    }

    fn step_exact(&mut self, h: f64) {
        let n_target = self.p.fan_max_rpm * self.fan / 100.0;
        self.rpm = n_target + (self.rpm - n_target) * (-h / self.p.fan_tau).exp();
        // The fan settles within seconds: use the loss rate at its final speed.
        let a = self.p.loss_rate(n_target);
        let e1 = (-a * h).exp();
        self.theta1 = self.theta1 * e1 + self.p.ks * self.bulb / a * (1.0 - e1);
        let e2 = (-h / self.p.slow_tau).exp();
        self.theta2 = self.theta2 * e2 + self.p.slow_gain * self.bulb * (1.0 - e2);
        let lt = self.light_target();
        self.light = lt + (self.light - lt) * (-h / self.p.light_tau).exp();
    }

    fn measure(&mut self) {
        let (nt, nl, nf) = if self.p.noise {
            (
                self.rng.normal() * self.p.temp_noise,
                self.rng.normal() * self.p.light_noise,
                self.rng.normal() * self.p.fan_noise,
            )
        } else {
            (0.0, 0.0, 0.0)
        };
        self.readings = Readings {
            temperature: quantize(self.true_temperature() + nt, self.p.temp_quantum),
            light: quantize(self.light + nl, self.p.light_quantum).clamp(0.0, 100.0),
            fan_speed: quantize(self.rpm + nf, self.p.fan_quantum).max(0.0),
        };
    }
}

/// A first-order-plus-dead-time model `K e^(-Td s)/(T s + 1)` identified from a step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fopdt {
    /// Static gain `K`, output units per input unit.
    pub gain: f64,
    /// Dead time, s.
    pub dead_time: f64,
    /// Pole `a = 1/T`, 1/s.
    pub a: f64,
    /// Output before the step.
    pub y0: f64,
    /// Root-mean-square residual of the fit.
    pub rms: f64,
}

impl Fopdt {
    /// The integrating gain `Ks = K·a` of the equivalent `Ks e^(-Td s)/(s + a)`.
    pub fn ks(&self) -> f64 {
        self.gain * self.a
    }
}

/// Fit a FOPDT model to an open-loop step response by least squares.
///
/// `t`, `y`: samples (any spacing; samples before `t_step` pin the initial level); the input
/// stepped by `du` at `t_step`. Model: `y = y0 + K·du·(1 − e^(−a(t − t_step − Td)))` after
/// the dead time, `y0` before. For each `(Td, a)` the best `(y0, K)` is linear least squares;
/// `Td` is searched on a 5 ms grid over `[0, td_max]`, `a` by golden section on `log a` over
/// `[1e-4, 10]` 1/s. Returns `None` for fewer than 4 samples, a zero step or degenerate data.
pub fn fit_fopdt(t: &[f64], y: &[f64], t_step: f64, du: f64, td_max: f64) -> Option<Fopdt> {
    if t.len() != y.len() || t.len() < 4 || du == 0.0 || !du.is_finite() {
        return None;
    }
    if t.iter().chain(y).any(|v| !v.is_finite()) {
        return None;
    }
    // Sum of squared residuals with the best (y0, K) for this (td, a).
    let sse = |td: f64, a: f64| -> (f64, f64, f64) {
        let (mut s11, mut s1g, mut sgg, mut s1y, mut sgy) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for (&ti, &yi) in t.iter().zip(y) {
            let tau = ti - t_step - td;
            let g = if tau > 0.0 {
                du * (1.0 - (-a * tau).exp())
            } else {
                0.0
            };
            s11 += 1.0;
            s1g += g;
            sgg += g * g;
            s1y += yi;
            sgy += g * yi;
        }
        let det = s11 * sgg - s1g * s1g;
        if det.abs() < 1e-300 {
            return (f64::INFINITY, 0.0, 0.0);
        }
        let y0 = (sgg * s1y - s1g * sgy) / det;
        let k = (s11 * sgy - s1g * s1y) / det;
        let mut e = 0.0;
        for (&ti, &yi) in t.iter().zip(y) {
            let tau = ti - t_step - td;
            let g = if tau > 0.0 {
                du * (1.0 - (-a * tau).exp())
            } else {
                0.0
            };
            e += (yi - y0 - k * g).powi(2);
        }
        (e, y0, k)
    };
    let best_a = |td: f64| -> (f64, f64) {
        let (mut lo, mut hi) = (1e-4f64.ln(), 10f64.ln());
        let phi = 0.5 * (5f64.sqrt() - 1.0);
        let mut x1 = hi - phi * (hi - lo);
        let mut x2 = lo + phi * (hi - lo);
        let mut f1 = sse(td, x1.exp()).0;
        let mut f2 = sse(td, x2.exp()).0;
        for _ in 0..60 {
            if f1 < f2 {
                hi = x2;
                x2 = x1;
                f2 = f1;
                x1 = hi - phi * (hi - lo);
                f1 = sse(td, x1.exp()).0;
            } else {
                lo = x1;
                x1 = x2;
                f1 = f2;
                x2 = lo + phi * (hi - lo);
                f2 = sse(td, x2.exp()).0;
            }
        }
        let a = (0.5 * (lo + hi)).exp();
        (a, sse(td, a).0)
    };
    let mut best: Option<(f64, f64, f64)> = None;
    let n_td = (td_max.max(0.0) / 0.005).round().min(2000.0) as usize;
    for i in 0..=n_td {
        let td = i as f64 * 0.005;
        let (a, e) = best_a(td);
        if best.is_none() || best.is_some_and(|b| e < b.2) {
            best = Some((td, a, e));
        }
    }
    let (td, a, e) = best?;
    let (_, y0, k) = sse(td, a);
    if !e.is_finite() {
        return None;
    }
    Some(Fopdt {
        gain: k,
        dead_time: td,
        a,
        y0,
        rms: (e / t.len() as f64).sqrt(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steady_state_is_the_documented_one() {
        let mut m = Tom1aModel::new(ModelParams {
            noise: false,
            ..ModelParams::default()
        })
        .unwrap();
        m.set_inputs(50.0, 5.0, 0.0);
        m.advance(3000.0);
        let p = m.params().clone();
        let expect = p.ambient + p.static_gain(300.0) * 50.0;
        assert!((m.true_temperature() - expect).abs() < 0.02);
        assert!((m.fan_speed() - 300.0).abs() <= 1.0);
        assert!((m.true_light() - (2.0 + 0.6 * 50.0)).abs() < 1e-6);
    }

    #[test]
    fn dead_time_delays_the_bulb() {
        let mut m = Tom1aModel::new(ModelParams {
            noise: false,
            temp_quantum: 0.0,
            ..ModelParams::default()
        })
        .unwrap();
        m.set_bulb(100.0);
        m.advance(0.299);
        assert_eq!(m.true_temperature(), 25.0);
        m.advance(0.011);
        assert!(m.true_temperature() > 25.0);
    }

    #[test]
    fn odd_inputs_never_panic() {
        let mut m = Tom1aModel::new(ModelParams::default()).unwrap();
        m.set_inputs(f64::NAN, f64::INFINITY, -5.0);
        assert_eq!(m.inputs(), (0.0, 100.0, 0.0));
        for dt in [f64::NAN, -1.0, 0.0, f64::INFINITY, 1e9] {
            m.advance(dt);
            assert!(m.temperature().is_finite());
        }
        assert!(Tom1aModel::new(ModelParams {
            step: 0.0,
            ..ModelParams::default()
        })
        .is_err());
    }
}
