//! Sine and cosine over [`Lane`], the same in every lane and on every CPU.

use super::Lane;

/// `pi/2 = P1 + P2 + P3`, `P1` and `P2` with 33 significant bits (so that `k P1`, `k P2` are
/// exact for `|k| < 2^20`), `P3` the rest to double precision (computed with mpmath).
const PIO2: [f64; 3] = [
    1.570_796_326_734_125_6,
    6.077_100_506_303_966e-11,
    2.022_266_248_795_950_6e-21,
];
/// Beyond this `|x|` the reduction is not exact: `libm` per lane.
const REDUCTION_LIMIT: f64 = 1e6;
/// `(-1)^k / (2k + 1)!`, `k = 1..7`: Taylor's sine on `|r| <= pi/4`, the first term left out
/// `(pi/4)^17 / 17! = 5e-17` (below half an ulp).
const SIN: [f64; 7] = [
    -1.0 / 6.0,
    1.0 / 120.0,
    -1.0 / 5040.0,
    1.0 / 362_880.0,
    -1.0 / 39_916_800.0,
    1.0 / 6_227_020_800.0,
    -1.0 / 1_307_674_368_000.0,
];
/// `(-1)^k / (2k)!`, `k = 1..8`: the cosine, the first term left out `(pi/4)^18 / 18! = 2e-18`.
const COS: [f64; 8] = [
    -0.5,
    1.0 / 24.0,
    -1.0 / 720.0,
    1.0 / 40_320.0,
    -1.0 / 3_628_800.0,
    1.0 / 479_001_600.0,
    -1.0 / 87_178_291_200.0,
    1.0 / 20_922_789_888_000.0,
];

/// `(sin x, cos x)` per lane, within 2 ulp, or 1.1e-16 absolute where `|sin|` or `|cos|` is
/// below 1/4 (tested against `libm`): `x = k pi/2 + r` with
/// `k = round(2 x / pi)` (three-part Cody-Waite reduction, exact for `|x| <= 1e6`), Taylor
/// polynomials in `r`, and the quadrant `k mod 4` choosing and signing them; lanes beyond
/// `1e6` (or NaN) take `libm`'s `sincos`.
#[inline(always)]
pub(crate) fn sincos<T: Lane>(x: T) -> (T, T) {
    let k = (x * T::splat(std::f64::consts::FRAC_2_PI)).round_even();
    let r = ((x - k * T::splat(PIO2[0])) - k * T::splat(PIO2[1])) - k * T::splat(PIO2[2]);
    let r2 = r * r;
    let mut ps = T::splat(SIN[6]);
    for c in SIN[..6].iter().rev() {
        ps = ps * r2 + T::splat(*c);
    }
    let s = r + r * (r2 * ps);
    let mut pc = T::splat(COS[7]);
    for c in COS[..7].iter().rev() {
        pc = pc * r2 + T::splat(*c);
    }
    let c = T::splat(1.0) + r2 * pc;
    // n = k mod 4 in {-2, -1, 0, 1, 2}: odd quadrants swap sin and cos
    let n = k - T::splat(4.0) * (k * T::splat(0.25)).round_even();
    let (one, two) = (T::splat(1.0), T::splat(2.0));
    let odd = n.abs().pick_eq(one, one, T::splat(0.0));
    let (sin_r, cos_r) = (odd.pick_eq(one, c, s), odd.pick_eq(one, s, c));
    let half_turn = n.abs().pick_eq(two, -one, one);
    let sin_sign = n.pick_eq(-one, -one, half_turn);
    let cos_sign = n.pick_eq(one, -one, half_turn);
    // sin(+-0) = +-0, which r + r^3 P(r^2) loses for -0
    let (mut sn, mut cs) = (
        x.pick_eq(T::splat(0.0), x, sin_sign * sin_r),
        cos_sign * cos_r,
    );
    if x.any_above(REDUCTION_LIMIT) {
        let big = |v: f64| v.abs() > REDUCTION_LIMIT || v.is_nan();
        sn = T::gather(|l| {
            if big(x.get(l)) {
                libm::sincos(x.get(l)).0
            } else {
                sn.get(l)
            }
        });
        cs = T::gather(|l| {
            if big(x.get(l)) {
                libm::sincos(x.get(l)).1
            } else {
                cs.get(l)
            }
        });
    }
    (sn, cs)
}
