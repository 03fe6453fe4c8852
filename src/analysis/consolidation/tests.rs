use super::*;

/// The constant-flux series solves its problem: the PDE, both boundary conditions and the volume
/// q t, checked by finite differences and quadrature, not by the formula.
#[test]
fn constant_flux_series_solves_its_problem() {
    let (d, q) = (0.64, 0.03);
    let phi = |z: f64, t: f64| constant_flux_phi(z, t, d, q);
    for &t in &[0.01, 0.1, 0.5, 2.0] {
        let (e, k) = (1e-4, 1e-5 * t);
        for &z in &[0.1, 0.37, 0.8] {
            let phi_t = (phi(z, t + k) - phi(z, t - k)) / (2.0 * k);
            let phi_zz = (phi(z + e, t) - 2.0 * phi(z, t) + phi(z - e, t)) / (e * e);
            assert!((phi_t - d * phi_zz).abs() < 1e-5 * q, "t={t} z={z}: {phi_t} vs {}", d * phi_zz);
        }
        // One-sided second-order differences at the ends.
        let slope_0 = (-3.0 * phi(0.0, t) + 4.0 * phi(e, t) - phi(2.0 * e, t)) / (2.0 * e);
        assert!((-d * slope_0 - q).abs() < 1e-6 * q, "t={t}: inflow {}", -d * slope_0);
        let slope_1 = (3.0 * phi(1.0, t) - 4.0 * phi(1.0 - e, t) + phi(1.0 - 2.0 * e, t)) / (2.0 * e);
        assert!(slope_1.abs() < 1e-6 * q, "t={t}: slope at Z = 1 {slope_1}");
        // Simpson's rule on 2000 intervals.
        let m = 2000;
        let volume: f64 = (0..=m)
            .map(|i| {
                let w = if i == 0 || i == m {
                    1.0
                } else if i % 2 == 1 {
                    4.0
                } else {
                    2.0
                };
                w * phi(i as f64 / m as f64, t)
            })
            .sum::<f64>()
            / (3.0 * m as f64);
        assert!((volume - q * t).abs() < 1e-12, "t={t}: volume {volume} vs {}", q * t);
    }
    assert_eq!(phi(0.3, 0.0), 0.0);
    assert!(phi(0.3, -1.0).is_nan() && phi(1.5, 1.0).is_nan());
}

fn rel_err(got: f64, want: f64) -> f64 {
    if want == 0.0 {
        got.abs()
    } else {
        ((got - want) / want).abs()
    }
}

/// Reference values from mpmath at 50 digits.
const ERFC_TABLE: &[(f64, f64)] = &[
    (-2.5, 1.999_593_047_982_555),
    (-1.0, 1.842_700_792_949_715),
    (-0.3, 1.328_626_759_459_127_4),
    (0.0, 1.0),
    (1e-10, 9.999_999_998_871_62e-1),
    (0.1, 8.875_370_839_817_15e-1),
    (0.3, 6.713_732_405_408_726e-1),
    (0.4999, 4.795_880_048_386_134e-1),
    (0.5, 4.795_001_221_869_535e-1),
    (0.75, 2.888_443_663_464_848_7e-1),
    (1.0, 1.572_992_070_502_851_3e-1),
    (1.5, 3.389_485_352_468_927_3e-2),
    (2.0, 4.677_734_981_047_266e-3),
    (2.5, 4.069_520_174_449_589e-4),
    (3.0, 2.209_049_699_858_544e-5),
    (3.9999, 1.542_996_121_555_817_7e-8),
    (4.0, 1.541_725_790_028_002e-8),
    (5.0, 1.537_459_794_428_035e-12),
    (6.5, 3.842_148_327_120_647_5e-20),
    (8.0, 1.122_429_717_298_292_7e-29),
    (10.0, 2.088_487_583_762_545e-45),
    (15.0, 7.212_994_172_451_207e-100),
    (20.0, 5.395_865_611_607_901e-176),
    (26.0, 5.663_192_408_856_143e-296),
];

#[test]
fn erfc_matches_known_values() {
    // The values quoted in the brief, to the digits given.
    assert!(rel_err(erfc(0.5), 0.479_500_122_186_953_5) < 1e-15);
    assert!(rel_err(erfc(1.0), 0.157_299_207_050_285_13) < 1e-15);
    assert!(rel_err(erfc(3.0), 2.209_049_699_858_544e-5) < 1e-15);
    assert!(rel_err(erfc(10.0), 2.088_487_583_762_545e-45) < 1e-15);
    for &(x, want) in ERFC_TABLE {
        let got = erfc(x);
        assert!(rel_err(got, want) < 1e-15, "erfc({x}) = {got:e}, want {want:e}, rel {:e}", rel_err(got, want));
    }
}

#[test]
fn erfc_special_arguments() {
    assert_eq!(erfc(f64::INFINITY), 0.0);
    assert_eq!(erfc(f64::NEG_INFINITY), 2.0);
    assert!(erfc(f64::NAN).is_nan());
    assert_eq!(erfc(40.0), 0.0);
    assert_eq!(erfc(-40.0), 2.0);
}

#[test]
fn erfc_is_accurate_on_both_sides_of_region_boundaries() {
    // The float just below each switch point, against mpmath.
    let table = [
        (0.499_999_999_999_999_94, 4.795_001_221_869_535_1e-1),
        (0.5, 4.795_001_221_869_535e-1),
        (3.999_999_999_999_999_6, 1.541_725_790_028_007_5e-8),
        (4.0, 1.541_725_790_028_002e-8),
    ];
    for (x, want) in table {
        assert!(rel_err(erfc(x), want) < 1e-15, "erfc({x:e})");
    }
}

#[test]
fn erfc_satisfies_its_derivative() {
    // d erfc/dx = -(2/sqrt(pi)) exp(-x^2), by a 4th-order central difference.
    for &x in &[0.2_f64, 0.49, 0.6, 1.3, 2.7, 3.99, 4.5, 6.0] {
        let h = 1e-3;
        let d = (erfc(x - 2.0 * h) - 8.0 * erfc(x - h) + 8.0 * erfc(x + h) - erfc(x + 2.0 * h)) / (12.0 * h);
        let want = -FRAC_2_SQRT_PI * (-x * x).exp();
        assert!(rel_err(d, want) < 1e-9, "x = {x}: {d:e} vs {want:e}");
    }
}

/// Reference values of `phi/phi_star` from mpmath at 50 digits.
const PHI_TABLE: &[(f64, f64, f64)] = &[
    (0.5, 1e-3, 5.089_468_973_814_373e-29),
    (1.0, 0.01, 3.074_919_588_856_071_3e-12),
    (1.0, 0.0025, 4.176_975_167_525_098_3e-45),
    (0.25, 0.05, 4.291_953_317_426_450_8e-1),
    (0.9, 0.2, 2.367_137_602_625_007_8e-1),
    (1.0, 0.5, 6.292_225_702_004_761e-1),
    (0.3, 1.0, 9.509_794_474_936_006e-1),
    (1.0, 3.0, 9.992_234_416_905_585e-1),
    (0.7, 10.0, 9.999_999_999_781_725e-1),
];

#[test]
fn phi_matches_high_precision_values() {
    for &(z, tau, want) in PHI_TABLE {
        // Split D t as D = 2, t = tau / 2 and scale by phi_star = 3.
        let got = consolidation_phi(z, tau / 2.0, 2.0, 3.0) / 3.0;
        // Ahead of the front phi ~ erfc(x), x = Z / (2 sqrt(D t)): one
        // rounding in x costs 2 x^2 ulps of phi, which no f64 evaluation
        // avoids. In absolute terms the error is far below one ulp of phi_star.
        let x2 = z * z / (4.0 * tau);
        assert!(rel_err(got, want) < 4e-15 * (1.0 + x2), "phi({z}, {tau}) = {got:e}, want {want:e}");
        assert!((got - want).abs() < 2e-16, "phi({z}, {tau})");
    }
}

#[test]
fn phi_at_the_switch_time_is_continuous() {
    let want = 5.892_559_436_713_947e-1;
    for &tau in &[IMAGE_SERIES_BELOW * (1.0 - f64::EPSILON), IMAGE_SERIES_BELOW] {
        let got = consolidation_phi(0.5, tau, 1.0, 1.0);
        assert!(rel_err(got, want) < 2e-15, "tau {tau}: {got:e}");
    }
}

#[test]
fn image_and_mode_forms_agree_in_the_overlap() {
    let mut worst: f64 = 0.0;
    for i in 0..=20 {
        let tau = 0.08 + 0.6 * f64::from(i) / 20.0;
        for j in 0..=20 {
            let z = f64::from(j) / 20.0;
            worst = worst.max((phi_images(z, tau) - phi_modes(z, tau)).abs());
        }
        worst = worst.max(rel_err(flux_images(tau), flux_modes(tau)));
        worst = worst.max(rel_err(volume_images(tau), volume_modes(tau)));
    }
    assert!(worst < 1e-15, "forms differ by {worst:e}");
}

#[test]
fn flux_and_volume_match_high_precision_values() {
    // (D t, -phi_Z(0)/phi_star, volume/phi_star), mpmath at 50 digits.
    let table = [
        (1e-3, 1.784_124_116_152_771_1e1, 3.568_248_232_305_542_3e-2),
        (0.05, 2.523_132_511_619_032_5, 2.523_132_521_777_547e-1),
        (0.3, 9.565_748_443_030_757e-1, 6.132_360_705_609_313e-1),
        (1.0, 1.696_099_453_959_83e-1, 9.312_596_784_633_371e-1),
        (4.0, 1.034_463_724_076_246_1e-4, 9.999_580_747_644_166e-1),
    ];
    for (tau, flux, volume) in table {
        let d = 0.25;
        let t = tau / d;
        let got_flux = consolidation_flux_in(t, d, 2.0) / (d * 2.0);
        let got_volume = consolidation_volume(t, d, 2.0) / 2.0;
        assert!(rel_err(got_flux, flux) < 4e-15, "flux at {tau}: {got_flux:e}");
        assert!(rel_err(got_volume, volume) < 4e-15, "volume at {tau}");
    }
}

#[test]
fn volume_tends_to_phi_star() {
    let phi_star = 0.37;
    assert!((consolidation_volume(50.0, 1.0, phi_star) - phi_star).abs() < 1e-16);
    assert_eq!(consolidation_volume(1e6, 1.0, phi_star), phi_star);
    assert_eq!(consolidation_volume(f64::INFINITY, 1.0, phi_star), phi_star);
    assert_eq!(consolidation_flux_in(1e6, 1.0, phi_star), 0.0);
    assert_eq!(consolidation_phi(0.8, 1e6, 1.0, phi_star), phi_star);
}

#[test]
fn volume_rate_is_the_inflow() {
    let (d, phi_star) = (0.7, 1.3);
    for &t in &[0.01_f64, 0.1, 0.4, 0.45, 0.5, 1.0, 3.0] {
        let h = 1e-4 * t;
        let rate = (consolidation_volume(t + h, d, phi_star) - consolidation_volume(t - h, d, phi_star)) / (2.0 * h);
        let flux = consolidation_flux_in(t, d, phi_star);
        assert!(rel_err(rate, flux) < 1e-7, "t = {t}: {rate:e} vs {flux:e}");
    }
}

#[test]
fn volume_is_the_integral_of_phi() {
    // Composite Simpson on 2000 panels: error ~1e-13 for these times.
    let (d, phi_star) = (1.5, 0.8);
    for &t in &[0.02_f64, 0.2, 1.0] {
        let n = 2000;
        let h = 1.0 / f64::from(n);
        let mut s = consolidation_phi(0.0, t, d, phi_star) + consolidation_phi(1.0, t, d, phi_star);
        for i in 1..n {
            let w = if i % 2 == 1 { 4.0 } else { 2.0 };
            s += w * consolidation_phi(f64::from(i) * h, t, d, phi_star);
        }
        let integral = s * h / 3.0;
        let volume = consolidation_volume(t, d, phi_star);
        assert!(rel_err(integral, volume) < 1e-11, "t = {t}");
    }
}

#[test]
fn boundary_value_holds_at_the_bathed_end() {
    let phi_star = 0.21;
    for &t in &[1e-12_f64, 1e-4, 0.01, 0.3, 0.32, 1.0, 10.0, 1e3] {
        let got = consolidation_phi(0.0, t, 1.0, phi_star);
        assert!(rel_err(got, phi_star) < 1e-15, "t = {t}: {got:e}");
    }
    assert_eq!(consolidation_phi(0.0, 0.0, 1.0, phi_star), phi_star);
}

#[test]
fn sealed_end_has_no_flux() {
    // One-sided second-order difference, error ~ h^2 phi_ZZZ.
    let d = 1.0;
    for &t in &[0.05_f64, 0.2, 0.5, 2.0] {
        let h = 1e-4;
        let p = |z: f64| consolidation_phi(z, t, d, 1.0);
        let slope = (3.0 * p(1.0) - 4.0 * p(1.0 - h) + p(1.0 - 2.0 * h)) / (2.0 * h);
        assert!(slope.abs() < 1e-7, "t = {t}: phi_Z(1) = {slope:e}");
    }
}

#[test]
fn inflow_is_minus_d_phi_z_at_the_bathed_end() {
    let d = 0.5;
    for &t in &[0.1_f64, 0.6, 2.0] {
        let h = 1e-4;
        let p = |z: f64| consolidation_phi(z, t, d, 1.0);
        let slope = (-3.0 * p(0.0) + 4.0 * p(h) - p(2.0 * h)) / (2.0 * h);
        let flux = consolidation_flux_in(t, d, 1.0);
        assert!(rel_err(-d * slope, flux) < 1e-6, "t = {t}");
    }
}

#[test]
fn pde_residual_vanishes() {
    let (d, phi_star) = (2.0, 0.6);
    for &(z, t) in &[(0.1_f64, 0.01_f64), (0.5, 0.1), (0.9, 0.15), (0.3, 0.5), (0.7, 1.0)] {
        let p = |z: f64, t: f64| consolidation_phi(z, t, d, phi_star);
        let (ht, hz) = (1e-5 * t, 1e-3);
        let phi_t = (p(z, t + ht) - p(z, t - ht)) / (2.0 * ht);
        let phi_zz = (p(z + hz, t) - 2.0 * p(z, t) + p(z - hz, t)) / (hz * hz);
        let scale = phi_t.abs().max(d * phi_zz.abs()).max(1e-3);
        let residual = (phi_t - d * phi_zz) / scale;
        assert!(residual.abs() < 1e-5, "({z}, {t}): residual {residual:e}");
    }
}

#[test]
fn initial_state_and_monotone_uptake() {
    assert_eq!(consolidation_phi(0.4, 0.0, 1.0, 1.0), 0.0);
    assert_eq!(consolidation_volume(0.0, 1.0, 1.0), 0.0);
    assert_eq!(consolidation_flux_in(0.0, 1.0, 1.0), f64::INFINITY);
    let mut last = 0.0;
    for i in 1..200 {
        let t = 1e-3 * f64::from(i) * f64::from(i);
        let p = consolidation_phi(0.6, t, 1.0, 1.0);
        assert!(p >= last && p <= 1.0);
        last = p;
    }
}

#[test]
fn bad_input_gives_nan() {
    assert!(consolidation_phi(0.5, -1.0, 1.0, 1.0).is_nan());
    assert!(consolidation_phi(1.5, 1.0, 1.0, 1.0).is_nan());
    assert!(consolidation_phi(-0.1, 1.0, 1.0, 1.0).is_nan());
    assert!(consolidation_phi(f64::NAN, 1.0, 1.0, 1.0).is_nan());
    assert!(consolidation_phi(0.5, f64::NAN, 1.0, 1.0).is_nan());
    assert!(consolidation_phi(0.5, 1.0, 0.0, 1.0).is_nan());
    assert!(consolidation_phi(0.5, 1.0, f64::INFINITY, 1.0).is_nan());
    assert!(consolidation_flux_in(-1.0, 1.0, 1.0).is_nan());
    assert!(consolidation_volume(1.0, -2.0, 1.0).is_nan());
}
