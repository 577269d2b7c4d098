//! chirp and gaussian_noise against closed forms: the chirp's zeros where its phase is a
//! multiple of π, the noise's first draws from SplitMix64's reference output, its moments, and
//! the portable logarithm against the platform's.

mod common;

use blocksim_blocks::sources::{portable_ln, GaussianNoise};
use blocksim_engine::block::{Block, SampleTime};
use common::*;

/// f0 = 1, f1 = 3, t1 = 2: cycles(t) = t + t²/2, so y = 0 where t + t²/2 = k/2, i.e.
/// t = -1 + √(1 + k); the frequency is 1 + t (3 Hz at t1 = 2, 5 Hz at t = 4: the same rate
/// after t1). At t = 0.25: y = 2 sin(2π · 0.28125).
#[test]
fn chirp_phase_and_zeros() {
    let b = build(
        "chirp",
        &[
            ("amplitude", n(2.0)),
            ("f0", n(1.0)),
            ("f1", n(3.0)),
            ("t1", n(2.0)),
        ],
    )
    .unwrap();
    let y = |t: f64| {
        let mut y = [f64::NAN];
        b.output(t, &[], &[], &mut y);
        y[0]
    };
    assert_eq!(y(0.0), 0.0);
    let expected = 2.0 * (2.0 * std::f64::consts::PI * 0.28125).sin();
    assert!((y(0.25) - expected).abs() < 1e-15, "{}", y(0.25));
    for k in 1..40 {
        let t = -1.0 + (1.0 + k as f64).sqrt();
        assert!(y(t).abs() < 1e-12, "y({t}) = {} at zero {k}", y(t));
        // Between zeros it reaches the amplitude's sign of the half cycle.
        let t_mid = -1.0 + (1.0 + k as f64 + 0.5).sqrt();
        let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
        assert!(
            (y(t_mid) - 2.0 * sign).abs() < 1e-9,
            "peak {k}: {}",
            y(t_mid)
        );
    }
    assert!(b.ports().inputs.is_empty());
    let e = build_err("chirp", &[("t1", n(0.0))]);
    assert_eq!(e.param.as_deref(), Some("t1"));
    let e = build_err("chirp", &[("f1", n(f64::INFINITY))]);
    assert_eq!(e.param.as_deref(), Some("f1"));
}

/// The first two draws of seed 0 from the published SplitMix64 outputs
/// (0xE220A8397B1DCDAF, 0x6E789E6AA1B965F4): r = (x >> 11) 2^-53, u = 2 r - 1, s = u² + v²
/// (< 1 here, so the pair is accepted), z = (u, v) √(-2 ln s / s); the block outputs
/// mean + √variance z.
#[test]
fn gaussian_first_draws_from_reference_splitmix() {
    let r = |x: u64| (x >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
    let (u, v) = (
        2.0 * r(0xE220_A839_7B1D_CDAF) - 1.0,
        2.0 * r(0x6E78_9E6A_A1B9_65F4) - 1.0,
    );
    let s = u * u + v * v;
    assert!(s < 1.0);
    let f = (-2.0 * s.ln() / s).sqrt();
    let mut b = build(
        "gaussian_noise",
        &[
            ("mean", n(1.5)),
            ("variance", n(4.0)),
            ("sample_time", n(0.1)),
        ],
    )
    .unwrap();
    assert_eq!(
        b.sample_time(),
        Some(SampleTime {
            period: 0.1,
            offset: 0.0
        })
    );
    let mut y = [0.0];
    b.output(0.0, &[], &[], &mut y);
    assert!((y[0] - (1.5 + 2.0 * u * f)).abs() < 1e-14, "{y:?}");
    b.update_discrete(0.0, &[], &[]).unwrap();
    b.output(0.0, &[], &[], &mut y);
    assert!((y[0] - (1.5 + 2.0 * v * f)).abs() < 1e-14, "{y:?}");
}

/// 200 000 draws, mean 1.5, variance 4 (σ = 2): the sample mean is within 5 standard errors
/// (5 σ/√N = 0.0224), the sample variance within 5 σ² √(2/N) = 0.0632, the share within one σ
/// within 5 √(p(1-p)/N) = 0.0052 of p = erf(1/√2) = 0.682689. Fixed seed: not flaky.
#[test]
fn gaussian_moments() {
    let mut g = GaussianNoise::new(1.5, 4.0, 12345, 0.1).unwrap();
    let n = 200_000;
    let (mut sum, mut sum2, mut within) = (0.0, 0.0, 0usize);
    for _ in 0..n {
        let x = g.value();
        sum += x;
        sum2 += x * x;
        within += usize::from((x - 1.5).abs() < 2.0);
        g.update_discrete(0.0, &[], &[]).unwrap();
    }
    let nf = n as f64;
    let mean = sum / nf;
    let var = sum2 / nf - mean * mean;
    assert!((mean - 1.5).abs() < 0.0224, "mean {mean}");
    assert!((var - 4.0).abs() < 0.0632, "variance {var}");
    let p = within as f64 / nf;
    assert!((p - 0.682_689).abs() < 0.0052, "share within 1σ {p}");
    // The same seed gives the same sequence; another seed another one.
    let mut a = GaussianNoise::new(0.0, 1.0, 7, 1.0).unwrap();
    let mut b = GaussianNoise::new(0.0, 1.0, 7, 1.0).unwrap();
    let mut c = GaussianNoise::new(0.0, 1.0, 8, 1.0).unwrap();
    let mut differs = false;
    for _ in 0..100 {
        assert_eq!(a.value().to_bits(), b.value().to_bits());
        differs |= a.value() != c.value();
        for g in [&mut a, &mut b, &mut c] {
            g.update_discrete(0.0, &[], &[]).unwrap();
        }
    }
    assert!(differs);
    // Variance 0: the mean, exactly.
    let z = GaussianNoise::new(3.0, 0.0, 1, 1.0).unwrap();
    assert_eq!(z.value(), 3.0);
}

/// The hand-written logarithm agrees with the platform's to 2 ulp over the range the polar
/// method uses (s in [2^-104, 1)) and beyond.
#[test]
fn portable_ln_matches_ln() {
    let mut x = 2f64.powi(-104);
    while x < 1e6 {
        for m in [1.0, 1.1, 1.414, 1.4143, 1.7, 1.999] {
            let v = x * m;
            let (a, b) = (portable_ln(v), v.ln());
            assert!(
                (a - b).abs() <= 2.0 * f64::EPSILON * b.abs().max(f64::MIN_POSITIVE),
                "ln({v}) = {b}, portable {a}"
            );
        }
        x *= 2.0;
    }
    assert_eq!(portable_ln(1.0), 0.0);
    let near = 1.0 + 1e-10;
    assert!((portable_ln(near) - near.ln()).abs() < 1e-25);
}

#[test]
fn gaussian_bad_settings() {
    let e = build_err(
        "gaussian_noise",
        &[("variance", n(-1.0)), ("sample_time", n(0.1))],
    );
    assert_eq!(
        (e.param.as_deref(), e.message.as_str()),
        (
            Some("variance"),
            "`variance` must be >= 0 and finite, got -1"
        )
    );
    let e = build_err("gaussian_noise", &[("sample_time", n(0.0))]);
    assert_eq!(e.param.as_deref(), Some("sample_time"));
    let e = build_err(
        "gaussian_noise",
        &[("seed", n(1.5)), ("sample_time", n(0.1))],
    );
    assert_eq!(e.param.as_deref(), Some("seed"));
}
