//! Maps of a polynomial to another variable, and the exact sums they are computed with:
//! `z <-> delta` (`z = 1 + dt delta`), the bilinear (Tustin) images, the even and odd parts
//! on the imaginary axis, and the delay factor of a delta-form nominal plant.

use crate::error::{Error, Result};

use super::{choose, Poly};

/// `sum a_i b_i` from its exact value: each product split exactly by a fused multiply-add, the
/// parts accumulated in a non-overlapping floating-point expansion (Shewchuk's
/// grow-expansion), so no cancellation is lost, and the expansion summed from its small end
/// (faithfully rounded: within one ulp of the exact sum). Errors if a product or the sum
/// overflows.
pub fn exact_dot(pairs: impl IntoIterator<Item = (f64, f64)>) -> Result<f64> {
    let mut parts: Vec<f64> = Vec::new();
    for (a, b) in pairs {
        let p = a * b;
        if !p.is_finite() {
            return Err(Error::Numerical(format!(
                "exact sum: the product {a:e} * {b:e} overflows"
            )));
        }
        let e = a.mul_add(b, -p);
        grow_expansion(&mut parts, p);
        grow_expansion(&mut parts, e);
    }
    // Components are non-overlapping and increasing in magnitude: summing from the small end
    // rounds the exact sum faithfully.
    let sum = parts.iter().fold(0.0, |acc, v| acc + v);
    if !sum.is_finite() {
        return Err(Error::Numerical(
            "exact sum: the sum overflows (coefficients too large for double precision)".into(),
        ));
    }
    Ok(sum)
}

fn grow_expansion(parts: &mut Vec<f64>, mut x: f64) {
    if x == 0.0 {
        return;
    }
    let mut kept = 0;
    for i in 0..parts.len() {
        let y = parts[i];
        let s = x + y;
        let bv = s - x;
        let err = (x - (s - bv)) + (y - bv);
        if err != 0.0 {
            parts[kept] = err;
            kept += 1;
        }
        x = s;
    }
    parts.truncate(kept);
    if x != 0.0 {
        parts.push(x);
    }
}

/// `(E, O)` with `p(jw) = E(w^2) + j w O(w^2)`: the even and odd parts of a real polynomial
/// in `y = w^2`.
pub fn even_odd(p: &Poly) -> Result<(Poly, Poly)> {
    let c = p.coeffs();
    let part = |start: usize| -> Result<Poly> {
        let v: Vec<f64> = c
            .iter()
            .skip(start)
            .step_by(2)
            .enumerate()
            .map(|(k, &a)| if k % 2 == 1 { -a } else { a })
            .collect();
        if v.is_empty() {
            Ok(Poly::zero())
        } else {
            Poly::new(v)
        }
    };
    Ok((part(0)?, part(1)?))
}

/// `|p(jw)|^2 = E^2 + y O^2` as a real polynomial in `y = w^2` ([`even_odd`]).
pub fn mag2_poly(p: &Poly) -> Result<Poly> {
    let (e, o) = even_odd(p)?;
    e.try_mul(&e)?.try_add(&o.try_mul(&o)?.shift_up(1))
}

/// `p((1 + s)/(1 - s)) (1 - s)^n`: the bilinear image of a z-polynomial, as a polynomial in `s`.
///
/// Each image coefficient is `sum_k c_k T(n, k, j)` with the integers `T(n, k, j)` = coefficient
/// of `s^j` in `(1 + s)^k (1 - s)^(n - k)`, and is computed as an exact sum rounded once
/// ([`exact_dot`]). The image of a z-polynomial with roots clustered near `z = 1` (a fast-sampled
/// filter) has tiny low-order coefficients that a floating-point expansion would bury in
/// rounding; a `(z + 1)^k` factor gives image coefficients that are exactly zero, not rounding.
pub fn bilinear(p: &Poly, n: usize) -> Result<Poly> {
    let mut image = vec![0.0; n + 1];
    for (j, out) in image.iter_mut().enumerate() {
        let pairs = p
            .coeffs()
            .iter()
            .enumerate()
            .map(|(k, &c)| (c, binomial_mix(n, k, j)));
        *out = exact_dot(pairs)?;
    }
    Poly::new(image)
}

/// `T(n, k, j)`: the coefficient of `s^j` in `(1 + s)^k (1 - s)^(n - k)`, an integer (exact in
/// `f64` while it stays below 2^53, i.e. for every order a filter has).
fn binomial_mix(n: usize, k: usize, j: usize) -> f64 {
    let mut sum = 0.0;
    for i in 0..=j.min(k) {
        let m = j - i;
        if m > n - k {
            continue;
        }
        let sign = if m % 2 == 1 { -1.0 } else { 1.0 };
        sum += sign * choose(k, i) * choose(n - k, m);
    }
    sum
}

/// `p(delta) (1 - s)^n` with `delta = (2/dt) s/(1 - s)`: the bilinear image of a
/// delta-polynomial, `sum_j c_j (2/dt)^j s^j (1 - s)^(n - j)`, each coefficient an exact sum
/// rounded once. Poles near `z = 1` sit near `delta = p` and map to `s ~ p dt / 2`: the image
/// keeps the prototype's scale, which the z route only approximates by exact summation.
pub fn bilinear_delta(p: &Poly, n: usize, dt: f64) -> Result<Poly> {
    let c: Vec<f64> = p
        .coeffs()
        .iter()
        .enumerate()
        .map(|(j, &v)| v * (2.0 / dt).powi(j as i32))
        .collect();
    let mut image = vec![0.0; n + 1];
    for (m, out) in image.iter_mut().enumerate() {
        // the coefficient of s^m in s^j (1 - s)^(n - j) is that of s^(m - j) in (1 - s)^(n - j)
        let pairs: Vec<(f64, f64)> = c
            .iter()
            .enumerate()
            .take(m + 1)
            .map(|(j, &v)| (v, binomial_mix(n - j, 0, m - j)))
            .collect();
        let sum = exact_dot(pairs.iter().copied())?;
        // A root at delta = -2/dt (z = -1: the Tustin images' and ZOH sampling zeros) makes the
        // top coefficients cancel exactly in exact arithmetic; here the products c_j (2/dt)^j
        // were rounded first, so what is left at rounding level of the terms is that zero.
        let terms: f64 = pairs.iter().map(|(a, b)| (a * b).abs()).sum();
        *out = if sum.abs() <= 32.0 * f64::EPSILON * terms {
            0.0
        } else {
            sum
        };
    }
    Poly::new(image)
}

/// `p(1 + dt delta)` as a polynomial in `delta`: `c_j = dt^j sum_k a_k C(k, j)`, the sum exact
/// and rounded once ([`exact_dot`]), so the low-order coefficients that hold a
/// fast-sampled filter's DC behaviour come out as accurately as the z coefficients define them.
pub fn z_to_delta(p: &Poly, dt: f64) -> Result<Poly> {
    let a = p.coeffs();
    let mut out = Vec::with_capacity(a.len());
    for j in 0..a.len() {
        let s = exact_dot(
            a.iter()
                .enumerate()
                .skip(j)
                .map(|(k, &c)| (c, choose(k, j))),
        )?;
        out.push(s * dt.powi(j as i32));
    }
    Poly::new(out)
}

/// `p((z - 1)/dt)` as a polynomial in `z`: `a_k = sum_j c_j dt^-j C(j, k) (-1)^(j - k)`.
pub fn delta_to_z(p: &Poly, dt: f64) -> Result<Poly> {
    let c: Vec<f64> = p
        .coeffs()
        .iter()
        .enumerate()
        .map(|(j, &v)| v / dt.powi(j as i32))
        .collect();
    let mut out = Vec::with_capacity(c.len());
    for k in 0..c.len() {
        let terms = c.iter().enumerate().skip(k).map(|(j, &v)| {
            let sign = if (j - k) % 2 == 1 { -1.0 } else { 1.0 };
            (v, sign * choose(j, k))
        });
        out.push(exact_dot(terms)?);
    }
    if out.iter().any(|v| !v.is_finite()) {
        return Err(Error::Numerical(format!(
            "the z coefficients of this delta-form function overflow at dt = {dt:e}"
        )));
    }
    Poly::new(out)
}

/// `den (1 + dt delta)^d`: the denominator of `P_n z^-d` in delta (`z = 1 + dt delta`); the
/// delay's poles at `z = 0` are stable.
pub fn with_delay(den: &Poly, dt: f64, d: usize) -> Result<Poly> {
    let shift = Poly::new(vec![1.0, dt])?;
    (0..d).try_fold(den.clone(), |acc, _| acc.try_mul(&shift))
}

/// `p(s)` of nominal degree `k` under `s = a v / (1 + b v)`, times `(1 + b v)^k`:
/// `sum_j p_j a^j v^j (1 + b v)^(k - j)`. With `v = delta`, `a = c dt / 2`, `b = dt / 2` this is
/// the Tustin map `s = c (z - 1)/(z + 1)` (`c = 2/dt`, or prewarped).
pub fn bilinear_sub(p: &Poly, k: usize, a: f64, b: f64) -> Result<Poly> {
    let mut out = vec![0.0; k + 1];
    for (j, &pj) in p.coeffs().iter().enumerate() {
        let head = pj * a.powi(j as i32);
        let mut binom = 1.0;
        for i in 0..=(k - j) {
            out[j + i] += head * binom * b.powi(i as i32);
            binom = binom * (k - j - i) as f64 / (i + 1) as f64;
        }
    }
    Poly::new(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_dot_keeps_what_cancels() {
        // (1 + 1e-17) - 1 computed as products: 1e-17 survives
        let v = exact_dot([(1.0, 1.0), (1e-17, 1.0), (-1.0, 1.0)]).unwrap();
        assert_eq!(v, 1e-17);
        // a^2 - 2 a + 1 = (1 - a)^2 with a = 1 - 2^-30: exactly 2^-60
        let a = 1.0 - 2f64.powi(-30);
        let v = exact_dot([(a, a), (-2.0 * a, 1.0), (1.0, 1.0)]).unwrap();
        assert_eq!(v, 2f64.powi(-60));
    }
}
