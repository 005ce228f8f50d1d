//! The discrete DOB as code for the drive: `d_hat[k] = (Q P_n^-1) y[k] - (Q z) u[k-1]`.
//!
//! A drive applies `u[k]` after sampling `y[k]`, so the estimator sees the command of the
//! previous sample; `Q z` is proper because `rho_q >= 1` in z. Each of the two blocks is
//! realised in the delta operator, in frequency-normalised observer canonical form
//! (`delta = w0 delta'`, `w0` the geometric mean of the pole magnitudes), and stepped as
//! `x += (Ts w0) (A' x + B' u)`: the coefficients are of order one whatever the sampling rate,
//! and the increments, not the states, carry the rounding (docs/digital.md). The same
//! [`Section::step`] is what [`DobFilter::run`] executes and what the generated C does.

use crate::error::{Error, Result};
use crate::poly::{freq_scale, Poly};
use crate::qfilter::QFilter;
use crate::tf::TransferFunction;

/// One proper delta-form block `N(delta')/D(delta')`, monic `D`, in observer canonical form.
#[derive(Clone, Debug, PartialEq)]
pub struct Section {
    /// `Ts w0`: the step of the normalised delta operator.
    h: f64,
    /// `a_0 .. a_{n-1}` of the monic normalised denominator.
    a: Vec<f64>,
    /// `b_0 .. b_{n-1}` of the strictly proper remainder.
    b: Vec<f64>,
    /// Direct feedthrough.
    d: f64,
}

impl Section {
    fn new(g: &TransferFunction) -> Result<Self> {
        let g = g.to_delta()?;
        let dt = g.dt().unwrap_or(1.0);
        let w0 = if g.den().degree() == 0 {
            1.0
        } else {
            freq_scale(g.den())
        };
        let den = g.den().scale_var(w0)?;
        let lead = den.leading();
        let den = den.scale(1.0 / lead)?;
        let num = g.num().scale_var(w0)?.scale(1.0 / lead)?;
        let (q, r) = num.div_rem(&den)?;
        let n = den.degree();
        Ok(Self {
            h: dt * w0,
            a: den.coeffs()[..n].to_vec(),
            b: (0..n)
                .map(|i| r.coeffs().get(i).copied().unwrap_or(0.0))
                .collect(),
            d: q.coeffs()[0],
        })
    }

    /// Number of states.
    pub fn n_states(&self) -> usize {
        self.a.len()
    }

    /// Output for input `u`, then the state update (observer form: `y = x_{n-1} + d u`,
    /// `x_i' = x_{i-1} - a_i x_{n-1} + b_i u`).
    #[inline]
    pub fn step(&self, x: &mut [f64], u: f64) -> f64 {
        let n = self.a.len();
        if n == 0 {
            return self.d * u;
        }
        let last = x[n - 1];
        let y = last + self.d * u;
        for i in (1..n).rev() {
            x[i] += self.h * (x[i - 1] - self.a[i] * last + self.b[i] * u);
        }
        x[0] += self.h * (-self.a[0] * last + self.b[0] * u);
        y
    }
}

/// The estimator `d_hat = G_y y + G_u u_prev` with `G_y = Q P_n^-1` and `G_u = -Q z`.
#[derive(Clone, Debug, PartialEq)]
pub struct DobFilter {
    y: Section,
    u: Section,
}

impl DobFilter {
    /// The estimator of a discrete Q (designed on a discrete nominal, or `QFilter::c2d`).
    pub fn new(q: &QFilter) -> Result<Self> {
        let Some(dt) = q.dt() else {
            return Err(Error::Timebase(
                "code for the drive needs a discrete Q: design_q on a discrete nominal, or c2d(q, Ts)".into(),
            ));
        };
        if q.rel_degree() < 1 {
            return Err(Error::InvalidValue(format!(
                "rho_q = {} in z: Q has a direct feedthrough, so d_hat[k] would need u[k], which the drive computes from d_hat[k]; design with rho_q >= 1 (c2d(q, Ts, 'zoh'), or design_q on the ZOH nominal)",
                q.rel_degree()
            )));
        }
        // Q (P_n z^-d)^-1: with a computation delay the design nominal includes z^-d, and
        // u_prev is the command computed (not yet applied) in the previous sample
        let gy = q.design_block()?;
        // -Q z: z = 1 + dt delta
        let gu = q
            .tf()
            .try_mul(&TransferFunction::new_delta(
                Poly::new(vec![1.0, dt])?,
                Poly::constant(1.0),
                dt,
            )?)?
            .neg();
        Ok(Self {
            y: Section::new(&gy)?,
            u: Section::new(&gu)?,
        })
    }

    /// States of the two blocks.
    pub fn n_states(&self) -> (usize, usize) {
        (self.y.n_states(), self.u.n_states())
    }

    /// `d_hat` for the sequences `y[k]` and `u_prev[k] = u[k-1]`, from zero state.
    pub fn run(&self, y: &[f64], u_prev: &[f64]) -> Result<Vec<f64>> {
        if y.len() != u_prev.len() {
            return Err(Error::Dimension(format!(
                "y has {} samples, u_prev {}",
                y.len(),
                u_prev.len()
            )));
        }
        crate::error::check_finite("y", y)?;
        crate::error::check_finite("u_prev", u_prev)?;
        let mut xy = vec![0.0; self.y.n_states()];
        let mut xu = vec![0.0; self.u.n_states()];
        Ok(y.iter()
            .zip(u_prev)
            .map(|(&yk, &uk)| self.y.step(&mut xy, yk) + self.u.step(&mut xu, uk))
            .collect())
    }

    /// C99 header and source: `NAME_state`, `NAME_init`, `NAME_step(s, y, u_prev)`.
    pub fn to_c(&self, name: &str, real: Real) -> Result<(String, String)> {
        check_identifier(name)?;
        let t = real.c_type();
        let guard = format!("{}_H", name.to_ascii_uppercase());
        let (ny, nu) = self.n_states();
        let header = format!(
            "/* Disturbance observer generated by dobkit: d_hat[k] = (Q P_n^-1) y[k] - (Q z) u[k-1],\n   \
             each block in the delta operator (docs/digital.md). C99, no allocation, no libm. */\n\
             #ifndef {guard}\n#define {guard}\n\n\
             typedef struct {{\n    {t} xy[{}];\n    {t} xu[{}];\n}} {name}_state;\n\n\
             void {name}_init({name}_state *s);\n\
             {t} {name}_step({name}_state *s, {t} y, {t} u_prev);\n\n#endif\n",
            ny.max(1),
            nu.max(1),
        );
        let mut src = format!("#include \"{name}.h\"\n\n");
        src.push_str(&format!(
            "void {name}_init({name}_state *s)\n{{\n    int i;\n    for (i = 0; i < {}; ++i) s->xy[i] = 0;\n    for (i = 0; i < {}; ++i) s->xu[i] = 0;\n}}\n\n",
            ny.max(1),
            nu.max(1)
        ));
        src.push_str(&format!(
            "{t} {name}_step({name}_state *s, {t} y, {t} u_prev)\n{{\n"
        ));
        for (sec, x, u, out) in [
            (&self.y, "s->xy", "y", "gy"),
            (&self.u, "s->xu", "u_prev", "gu"),
        ] {
            src.push_str(&emit_section(sec, x, u, out, real));
        }
        src.push_str("    return gy + gu;\n}\n");
        Ok((header, src))
    }
}

fn emit_section(s: &Section, x: &str, u: &str, out: &str, real: Real) -> String {
    let lit = |v: f64| real.literal(v);
    let n = s.n_states();
    let t = real.c_type();
    if n == 0 {
        return format!("    const {t} {out} = {} * {u};\n", lit(s.d));
    }
    let mut c = format!(
        "    const {t} {out}_last = {x}[{}];\n    const {t} {out} = {out}_last + {} * {u};\n",
        n - 1,
        lit(s.d)
    );
    for i in (1..n).rev() {
        c.push_str(&format!(
            "    {x}[{i}] += {} * ({x}[{}] - {} * {out}_last + {} * {u});\n",
            lit(s.h),
            i - 1,
            lit(s.a[i]),
            lit(s.b[i])
        ));
    }
    c.push_str(&format!(
        "    {x}[0] += {} * ({} * {u} - {} * {out}_last);\n",
        lit(s.h),
        lit(s.b[0]),
        lit(s.a[0])
    ));
    c
}

/// The C floating type of the generated code.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Real {
    /// `double`: the same arithmetic as [`DobFilter::run`].
    Double,
    /// `float`, with the coefficients rounded to single precision.
    Float,
}

impl Real {
    fn c_type(self) -> &'static str {
        match self {
            Real::Double => "double",
            Real::Float => "float",
        }
    }

    /// A literal that reads back as exactly this value (17 significant digits round-trip a
    /// double; a float literal is the double rounded once to single precision).
    fn literal(self, v: f64) -> String {
        match self {
            Real::Double => format!("{v:.16e}"),
            Real::Float => format!("{:.8e}f", v as f32),
        }
    }
}

const C_KEYWORDS: &[&str] = &[
    "auto", "break", "case", "char", "const", "continue", "default", "do", "double", "else",
    "enum", "extern", "float", "for", "goto", "if", "inline", "int", "long", "register",
    "restrict", "return", "short", "signed", "sizeof", "static", "struct", "switch", "typedef",
    "union", "unsigned", "void", "volatile", "while",
];

fn check_identifier(name: &str) -> Result<()> {
    let mut chars = name.chars();
    let ok = matches!(chars.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
        && !C_KEYWORDS.contains(&name);
    if ok {
        Ok(())
    } else {
        Err(Error::InvalidValue(format!(
            "name must be a C identifier (letters, digits, '_', not starting with a digit, not a keyword), got {name:?}"
        )))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::qfilter::{design_q, QSpec};

    fn discrete_q(ts: f64, w: f64, n_i: usize) -> QFilter {
        // ZOH of 1/(2 s^2): Ts^2 (z + 1) / (4 (z - 1)^2)
        let p = TransferFunction::new(
            Poly::new(vec![ts * ts / 4.0, ts * ts / 4.0]).unwrap(),
            Poly::new(vec![1.0, -2.0, 1.0]).unwrap(),
            Some(ts),
        )
        .unwrap();
        let spec = QSpec {
            cutoff: Some(w),
            integrators: n_i,
            ..QSpec::default()
        };
        design_q(&p, &spec).unwrap()
    }

    #[test]
    fn estimate_of_a_constant_disturbance_converges() {
        // the sampled plant y = P u + P d with u = 0 and a step d: d_hat -> d (n_i >= 1)
        let (ts, w) = (1e-4, 200.0);
        let q = discrete_q(ts, w, 2);
        let f = DobFilter::new(&q).unwrap();
        let n = 20000;
        // y[k] of the ZOH plant 1/(2 s^2) for a unit step input applied from k = 0: k^2 Ts^2 / 4
        let y: Vec<f64> = (0..n).map(|k| (k as f64 * ts).powi(2) / 4.0).collect();
        let d = f.run(&y, &vec![0.0; n]).unwrap();
        assert!((d[n - 1] - 1.0).abs() <= 1e-9, "{}", d[n - 1]);
    }

    #[test]
    fn refusals() {
        let q = discrete_q(1e-3, 100.0, 1);
        let f = DobFilter::new(&q).unwrap();
        for bad in ["", "1x", "a-b", "int", "dob kit"] {
            assert!(
                matches!(f.to_c(bad, Real::Double), Err(Error::InvalidValue(_))),
                "{bad}"
            );
        }
        assert!(matches!(f.run(&[1.0], &[]), Err(Error::Dimension(_))));
        assert!(matches!(
            f.run(&[f64::NAN], &[0.0]),
            Err(Error::InvalidValue(_))
        ));
        let cont = design_q(
            &TransferFunction::new(Poly::constant(1.0), Poly::monomial(1), None).unwrap(),
            &QSpec {
                cutoff: Some(1.0),
                ..QSpec::default()
            },
        )
        .unwrap();
        assert!(matches!(DobFilter::new(&cont), Err(Error::Timebase(_))));
        let tustin = cont
            .c2d(1e-2, crate::discrete::Method::Tustin { prewarp: None })
            .unwrap();
        assert!(matches!(
            DobFilter::new(&tustin),
            Err(Error::InvalidValue(_))
        ));
    }
}
