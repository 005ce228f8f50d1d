//! A designed continuous Q sampled with its structure kept (ZOH or Tustin).

use super::*;

impl QFilter {
    /// The discrete Q that keeps this design's structure (eqs. 18-22 in delta): `1 - Q` keeps
    /// `(z - 1)^n_i` exactly and `Q(1) = 1`, which no per-block discretisation does.
    ///
    /// * ZOH: the design redone on the ZOH image of the nominal ([`crate::discrete::zoh_delta`])
    ///   with this design's poles mapped exactly (`z = e^{p dt}`), so `Q P_n^-1` is the
    ///   causal, stable block for the sampled plant. `N_u` takes the image's zeros on or outside
    ///   the unit circle (sampling zeros included) and `rho_q` in z makes the order `n_q` the
    ///   continuous design's.
    /// * Tustin: `Q(c (z - 1)/(z + 1))` with every factor of eq. (21) mapped, so `Q P_n^-1` is
    ///   exactly the Tustin image of the continuous block (the map is a ring homomorphism);
    ///   `rho_q` in z is 0.
    pub fn c2d(&self, ts: f64, method: crate::discrete::Method) -> Result<QFilter> {
        use crate::discrete::Method;
        if self.domain != Domain::S {
            return Err(Error::Timebase(
                "c2d needs a continuous-time Q; this one is already discrete".into(),
            ));
        }
        crate::discrete::check_ts(ts)?;
        let domain = Domain::Delta(ts);
        match method {
            Method::Zoh => {
                let p = crate::discrete::zoh_delta(&self.nominal()?, ts)?;
                let zeros = if p.num().degree() == 0 {
                    Vec::new()
                } else {
                    conjugate_closed(&p.num().roots()?, 1e-9)?
                };
                let n_u = auto_nu(&zeros, domain).len();
                let rho_p = p.den().degree() - p.num().degree();
                let rho_q = (self.order + 1)
                    .checked_sub(self.integrators + n_u)
                    .filter(|&r| r >= rho_p);
                let Some(rho_q) = rho_q else {
                    return Err(Error::InvalidValue(format!(
                        "the ZOH nominal has n_u = {n_u} zeros on or outside the unit circle: an order-{} Q with n_i = {} cannot keep rho_q >= {rho_p} (eq. 22 in z); design a higher-order Q",
                        self.order, self.integrators
                    )));
                };
                design_q(
                    &p,
                    &QSpec {
                        cutoff: None,
                        integrators: self.integrators,
                        relative_degree: Some(rho_q),
                        prototype: Prototype::Poles(self.poles.clone()),
                        unstable_zeros: UnstableZeros::Auto,
                        delay: 0,
                    },
                )
            }
            Method::Tustin { prewarp } => {
                let c = match prewarp {
                    None => 2.0 / ts,
                    Some(w) => {
                        crate::discrete::check_prewarp(w, ts)?;
                        w / (w * ts / 2.0).tan()
                    }
                };
                let (a, b) = (c * ts / 2.0, ts / 2.0);
                let map = |p: &Poly, k: usize| bilinear_sub(p, k, a, b);
                let (n_q, n_i, n_u) = (self.order, self.integrators, self.n_u.degree());
                let rho_q = self.relative_degree;
                let f = map(self.tf.den(), n_q)?;
                let n_u_poly = map(&self.n_u, n_u)?;
                // R (1 + b delta)^rho_q: its coefficients above n_i - 1 complete eq. (21)'s R
                let lift = Poly::new(vec![1.0, b])?;
                let r_full =
                    (0..rho_q).try_fold(map(&self.r, n_i - 1)?, |acc, _| acc.try_mul(&lift))?;
                let (r, qnum) = eq21_numerator(
                    &f,
                    &n_u_poly,
                    n_i,
                    r_full.coeffs().get(n_i..).unwrap_or(&[]),
                )?;
                let n_p = self.plant_den.degree();
                let n_s = self.plant_ns.degree();
                let rho_p = n_p - n_u - n_s;
                let ns_image = map(&self.plant_ns, n_s)?;
                let ns = (0..rho_p).try_fold(ns_image.clone(), |acc, _| acc.try_mul(&lift))?;
                // Q P_n^-1 = R D / (F N_s) mapped as one function: (1 + b delta)^(rho_q - rho_p)
                let d_image = map(&self.plant_den, n_p)?;
                let block_num = (rho_p..rho_q)
                    .try_fold(map(&self.r, n_i - 1)?.try_mul(&d_image)?, |acc, _| {
                        acc.try_mul(&lift)
                    })?;
                let block = Some((block_num, f.try_mul(&ns_image)?, ns_image));
                Ok(QFilter {
                    tf: domain.tf(qnum, f)?,
                    order: n_q,
                    relative_degree: 0,
                    integrators: n_i,
                    poles: self.poles.iter().map(|&p| p / (a - b * p)).collect(),
                    n_u: n_u_poly,
                    r,
                    plant_den: d_image,
                    plant_ns: ns,
                    domain,
                    delay: 0,
                    block,
                })
            }
        }
    }
}
