//! The `udaq28lt` dialect: the serial protocol of the DIGICON uDAQ28/LT thermo-optical plant,
//! as its three public drivers (MATLAB S-function, Scicos block, libusb C driver) speak it.
//!
//! ```text
//! host -> rig   S<bulb>,<fan>,<led>        integers 0..255 (percent × 2.55, rounded, clamped)
//! rig  -> host  T Tf L Lf I N              six integers: temperature, filtered temperature,
//!                                          light, filtered light, fan current, fan rpm (raw)
//! ```
//!
//! Whether a given firmware (TOM1A's is not published) speaks exactly this is not known, so
//! the scale, the order of the command fields, the order of the reply fields and the
//! calibration of each quantity (an expression of `raw`) are configuration; the defaults
//! are the drivers' (see `hw/PROTOCOL.md`, "The udaq28lt dialect").

use blocksim_engine::load::expr::{self, Expr, Functions, Scope};

use crate::error::{HwError, Result};

/// The readings of the dialect in the block's output order: the three of every dialect
/// first, then the extra channels of this one.
pub const READINGS: [&str; 6] = [
    "temperature",
    "light",
    "fan_speed",
    "temperature_filtered",
    "light_filtered",
    "fan_current",
];

/// The reply's field order of the drivers: temperature, filtered temperature, light, filtered
/// light, fan current, fan rpm (as indices into [`READINGS`]).
pub const DEFAULT_REPLY_ORDER: [usize; 6] = [0, 3, 1, 4, 5, 2];

/// The quantities that have a calibration; a filtered channel shares its quantity's.
pub const QUANTITIES: [&str; 4] = ["temperature", "light", "fan_current", "fan_speed"];

/// The quantity (index into [`QUANTITIES`]) of each reading of [`READINGS`].
const QUANTITY_OF: [usize; 6] = [0, 1, 3, 0, 1, 2];

/// The default calibrations (the MATLAB driver's; the others are in `hw/PROTOCOL.md`).
pub const DEFAULT_CALIBRATION: [&str; 4] = ["raw/40.96", "raw/40.96", "raw/81.91", "raw/1.67"];

/// Command integers per percent: the MATLAB driver's `round(percent*2.55)`.
pub const DEFAULT_SCALE: f64 = 2.55;

/// The largest raw integer a reply field may carry (the drivers read 16-bit words at most);
/// larger, or negative, is a malformed line.
pub const RAW_MAX: i64 = 65535;

/// Malformed replies retried per sample by default (the C driver's 20).
pub const DEFAULT_MAX_RETRIES: u64 = 20;

/// Default implausible jump between two samples: temperature °C, light %.
pub const DEFAULT_MAX_JUMP: [f64; 2] = [5.0, 50.0];

/// A calibration: an expression of `raw` giving the quantity in its unit.
#[derive(Clone, Debug, PartialEq)]
pub struct Calibration {
    text: String,
    expr: Expr,
}

impl Calibration {
    /// Parse `text`; it may use `raw`, numbers, the constants and functions of parameter
    /// expressions (the built-in math ones: a calibration is the rig's, not the diagram's), and no
    /// other name; it must be finite at raw = 0 and at [`RAW_MAX`].
    pub fn new(quantity: &str, text: &str) -> Result<Calibration> {
        let bad = |m: String| {
            HwError::Config(format!(
                "bad calibration `{text}` for `{quantity}`: {m}; write an expression of `raw`, e.g. `raw/40.96`"
            ))
        };
        let expr = expr::parse(text, &Functions::default()).map_err(|e| bad(e.to_string()))?;
        let mut names = Vec::new();
        expr.names(&mut names);
        if let Some(other) = names.iter().find(|n| *n != "raw") {
            return Err(bad(format!("unknown name `{other}` (only `raw` is known)")));
        }
        let c = Calibration {
            text: text.to_string(),
            expr,
        };
        for raw in [0, RAW_MAX] {
            let v = c.apply(raw).map_err(|e| bad(e.to_string()))?;
            if !v.is_finite() {
                return Err(bad(format!("it is {v} at raw = {raw}")));
            }
        }
        Ok(c)
    }

    /// The expression as written.
    pub fn text(&self) -> &str {
        &self.text
    }

    /// The quantity for a raw reading.
    pub fn apply(&self, raw: i64) -> Result<f64> {
        let mut scope = Scope::default();
        scope.values.insert("raw".into(), raw as f64);
        self.expr
            .eval(&scope)
            .map_err(|e| HwError::Config(format!("calibration `{}`: {e}", self.text)))
    }

    /// The raw integer in `0..=RAW_MAX` whose calibrated value is nearest `value` (the
    /// virtual rig writes its readings through the block's calibration this way). Bisection:
    /// the calibration must be monotonic, as every ADC scaling is.
    pub fn invert(&self, value: f64) -> Result<i64> {
        let f = |raw: i64| self.apply(raw).unwrap_or(f64::NAN);
        let (f0, f1) = (f(0), f(RAW_MAX));
        let rising = f1 >= f0;
        let below = |raw: i64| {
            if rising {
                f(raw) < value
            } else {
                f(raw) > value
            }
        };
        let (mut lo, mut hi) = (0i64, RAW_MAX);
        if !below(lo) {
            return Ok(0);
        }
        if below(hi) {
            return Ok(RAW_MAX);
        }
        // Invariant: below(lo), !below(hi).
        while hi - lo > 1 {
            let mid = lo + (hi - lo) / 2;
            if below(mid) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        Ok(if (f(lo) - value).abs() <= (f(hi) - value).abs() {
            lo
        } else {
            hi
        })
    }
}

/// The dialect's configuration.
#[derive(Clone, Debug, PartialEq)]
pub struct Udaq {
    /// Command integers per percent (`round(percent × scale)`, clamped to 0..=255).
    pub scale: f64,
    /// Wire position `k` of the command carries input `command_order[k]` (0 bulb, 1 fan,
    /// 2 led); the drivers' `[0, 1, 2]`, one C variant's `[0, 2, 1]`.
    pub command_order: [usize; 3],
    /// Reply field `k` is reading `reply_order[k]` (index into [`READINGS`]).
    pub reply_order: [usize; 6],
    /// Per quantity of [`QUANTITIES`].
    pub calibration: [Calibration; 4],
}

impl Default for Udaq {
    fn default() -> Udaq {
        Udaq {
            scale: DEFAULT_SCALE,
            command_order: [0, 1, 2],
            reply_order: DEFAULT_REPLY_ORDER,
            // The defaults are valid expressions; a failure here is impossible.
            calibration: std::array::from_fn(|q| {
                Calibration::new(QUANTITIES[q], DEFAULT_CALIBRATION[q])
                    .unwrap_or_else(|_| unreachable!())
            }),
        }
    }
}

const COMMANDS: [&str; 3] = ["bulb", "fan", "led"];

/// Parse an order: `names` each once, separated by commas (and spaces).
pub fn parse_order<const N: usize>(field: &str, text: &str, names: &[&str]) -> Result<[usize; N]> {
    let bad = |m: String| {
        HwError::Config(format!(
            "bad `{field}` \"{text}\": {m}; expected the {N} names {} in wire order, separated by commas",
            names.join(", ")
        ))
    };
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != N {
        return Err(bad(format!("{} names", parts.len())));
    }
    let mut out = [0usize; N];
    for (k, p) in parts.iter().enumerate() {
        let i = names
            .iter()
            .position(|n| n == p)
            .ok_or_else(|| bad(format!("unknown name `{p}`")))?;
        if out[..k].contains(&i) {
            return Err(bad(format!("`{p}` appears twice")));
        }
        out[k] = i;
    }
    Ok(out)
}

impl Udaq {
    /// The command integer for `percent`.
    pub fn to_wire(&self, percent: f64) -> u8 {
        (percent * self.scale).round().clamp(0.0, 255.0) as u8
    }

    /// `S<a>,<b>,<c>` for these inputs in % (bulb, fan, led).
    pub fn format_command(&self, inputs: [f64; 3]) -> String {
        let [a, b, c] = self.command_order.map(|i| self.to_wire(inputs[i]));
        format!("S{a},{b},{c}")
    }

    /// The inputs in % (bulb, fan, led) of a command line (the virtual rig's side).
    pub fn parse_command(&self, line: &[u8]) -> Result<[f64; 3]> {
        let text = std::str::from_utf8(line.trim_ascii())
            .map_err(|_| HwError::protocol("not ASCII", line))?;
        let body = text.strip_prefix('S').ok_or_else(|| {
            HwError::protocol("expected `S<bulb>,<fan>,<led>` (integers 0..255)", line)
        })?;
        let parts: Vec<&str> = body.split(',').collect();
        if parts.len() != 3 {
            return Err(HwError::protocol(
                format!("expected 3 integers after `S`, found {}", parts.len()),
                line,
            ));
        }
        let mut out = [0.0; 3];
        for (k, p) in parts.iter().enumerate() {
            let v: u8 = p.parse().map_err(|_| {
                HwError::protocol(
                    format!(
                        "`{p}` is not an integer 0..255 (`{}`)",
                        COMMANDS[self.command_order[k]]
                    ),
                    line,
                )
            })?;
            out[self.command_order[k]] = f64::from(v) / self.scale;
        }
        Ok(out)
    }

    /// Six raw integers, calibrated, in [`READINGS`] order.
    pub fn parse_reply(&self, line: &[u8]) -> Result<[f64; 6]> {
        let text = std::str::from_utf8(line.trim_ascii())
            .map_err(|_| HwError::protocol("not ASCII", line))?;
        let fields: Vec<&str> = text.split_ascii_whitespace().collect();
        if fields.len() != 6 {
            return Err(HwError::protocol(
                format!(
                    "expected 6 integers ({}), found {} fields",
                    self.reply_order.map(|i| READINGS[i]).join(" "),
                    fields.len()
                ),
                line,
            ));
        }
        let mut out = [0.0; 6];
        for (k, f) in fields.iter().enumerate() {
            let reading = self.reply_order[k];
            let raw: i64 = f
                .parse()
                .ok()
                .filter(|r| (0..=RAW_MAX).contains(r))
                .ok_or_else(|| {
                    HwError::protocol(
                        format!(
                            "field {} (`{}`) is `{f}`, not an integer 0..{RAW_MAX}",
                            k + 1,
                            READINGS[reading]
                        ),
                        line,
                    )
                })?;
            out[reading] = self.calibration[QUANTITY_OF[reading]].apply(raw)?;
        }
        Ok(out)
    }

    /// The reply line for readings in [`READINGS`] order (the virtual rig's side): each
    /// through the inverse of its calibration.
    pub fn format_reply(&self, readings: [f64; 6]) -> Result<String> {
        let mut fields = Vec::with_capacity(6);
        for reading in self.reply_order {
            fields.push(
                self.calibration[QUANTITY_OF[reading]]
                    .invert(readings[reading])?
                    .to_string(),
            );
        }
        Ok(fields.join(" "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn commands_are_integers_in_wire_order() {
        let u = Udaq::default();
        // 50 × 2.55 is 127.49999999999999 in binary floating point (MATLAB's round gives 127
        // too); round(5 × 2.55 = 12.75) = 13; 10 × 2.55 = 25.5 rounds away from zero: 26.
        assert_eq!(u.format_command([50.0, 5.0, 0.0]), "S127,13,0");
        assert_eq!(u.format_command([10.0, 0.0, 0.0]), "S26,0,0");
        assert_eq!(u.format_command([100.0, 120.0, -3.0]), "S255,255,0");
        let v = Udaq {
            command_order: parse_order("command_order", "bulb, led, fan", &COMMANDS).unwrap(),
            ..Udaq::default()
        };
        assert_eq!(v.format_command([50.0, 5.0, 0.0]), "S127,0,13");
        let back = v.parse_command(b"S127,0,13").unwrap();
        assert_eq!(back, [127.0 / 2.55, 13.0 / 2.55, 0.0]);
        assert!(v.parse_command(b"S128,0").is_err());
        assert!(v.parse_command(b"S256,0,0").is_err());
        assert!(parse_order::<3>("command_order", "bulb,bulb,fan", &COMMANDS).is_err());
    }

    #[test]
    fn replies_are_calibrated_from_the_table() {
        let u = Udaq::default();
        // 1280/40.96 = 31.25 °C, 1290/40.96 = 31.4941..., 2048/40.96 = 50 %,
        // 819.1/81.91: 1638/81.91 = 19.9975..., 501/1.67 = 300 rpm.
        let r = u.parse_reply(b"1280 1290 2048 2040 1638 501").unwrap();
        assert_eq!(r[0], 31.25);
        assert_eq!(r[3], 1290.0 / 40.96);
        assert_eq!(r[1], 50.0);
        assert_eq!(r[4], 2040.0 / 40.96);
        assert_eq!(r[5], 1638.0 / 81.91);
        assert_eq!(r[2], 300.0);
        let e = u.parse_reply(b"1280 1290 2048").unwrap_err().to_string();
        assert!(e.contains("expected 6 integers"), "{e}");
        let e = u.parse_reply(b"1280 x 2048 1 1 1").unwrap_err().to_string();
        assert!(e.contains("field 2 (`temperature_filtered`) is `x`"), "{e}");
        assert!(u.parse_reply(b"1280 -1 2048 1 1 1").is_err());
        // The other drivers' calibration, as an expression.
        let alt = Udaq {
            calibration: [
                Calibration::new("temperature", "raw/28.6705").unwrap(),
                Calibration::new("light", "raw/40.95").unwrap(),
                Calibration::new("fan_current", "raw/81.92").unwrap(),
                Calibration::new("fan_speed", "raw").unwrap(),
            ],
            ..Udaq::default()
        };
        let r = alt.parse_reply(b"1000 0 4095 0 8192 1200").unwrap();
        assert_eq!(r, [1000.0 / 28.6705, 100.0, 1200.0, 0.0, 0.0, 100.0]);
        assert!(Calibration::new("temperature", "raw/t").is_err());
        assert!(Calibration::new("temperature", "1/raw").is_err());
    }

    #[test]
    fn the_virtual_side_inverts_the_calibration() {
        let u = Udaq::default();
        // 31.42 °C × 40.96 = 1286.96 → 1287; 300 rpm × 1.67 = 501.
        let line = u
            .format_reply([31.42, 50.0, 300.0, 31.42, 50.0, 20.0])
            .unwrap();
        assert_eq!(line, "1287 1287 2048 2048 1638 501");
        let c = Calibration::new("t", "100 - raw/10").unwrap();
        assert_eq!(c.invert(90.0).unwrap(), 100);
        assert_eq!(c.invert(1e9).unwrap(), 0);
    }
}
