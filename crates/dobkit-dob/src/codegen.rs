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

impl Section {
    /// `sum_j |C Phi^j e_i|` for each state `i` (`Phi = I + h A'`, `C = e_{n-1}`): the l1 norm
    /// of the impulse response from an injection into state `i` to the output. Iterated
    /// until the tail is below `1e-14` of the sum (at most `limit` steps).
    fn injection_l1(&self, limit: usize) -> Result<Vec<f64>> {
        let n = self.n_states();
        let mut v = vec![0.0; n];
        if n == 0 {
            return Ok(v);
        }
        v[n - 1] = 1.0; // the row C Phi^0
        let mut sum = vec![0.0; n];
        let mut next = vec![0.0; n];
        for step in 0..limit {
            let size: f64 = v.iter().map(|x| x.abs()).sum();
            sum.iter_mut().zip(&v).for_each(|(s, x)| *s += x.abs());
            let total: f64 = sum.iter().sum();
            if step > 8 * n && size <= 1e-14 * total {
                return Ok(sum);
            }
            // next = v Phi = v + h v A' with A' the observer companion form:
            // (v A')_j = v_{j+1} (j < n-1), (v A')_{n-1} = -sum_i v_i a_i
            let last: f64 = -v.iter().zip(&self.a).map(|(x, a)| x * a).sum::<f64>();
            for j in 0..n {
                let va = if j + 1 < n { v[j + 1] } else { last };
                next[j] = v[j] + self.h * va;
            }
            std::mem::swap(&mut v, &mut next);
        }
        Err(Error::Numerical(format!(
            "the float error bound needs the impulse response to decay, and it has not after {limit} samples (poles too close to z = 1 for this bound)"
        )))
    }

    /// Runs the block in double precision, and returns the first-order bound on how far the
    /// same block in single precision (coefficients and arithmetic) can be from it after
    /// `u.len()` samples, given `input_err` already in its input. See
    /// [`DobFilter::float_error_bound`].
    fn float_bound(&self, u: &[f64], l1_self: f64, inj: &[f64]) -> f64 {
        let n = self.n_states();
        let eps = f64::from(f32::EPSILON) / 2.0; // unit roundoff of f32
        let mut x = vec![0.0f64; n];
        let mut eta = vec![0.0f64; n];
        let (mut out_max, mut y_max, mut u_max) = (0.0f64, 0.0f64, 0.0f64);
        for &uk in u {
            u_max = u_max.max(uk.abs());
            if n == 0 {
                y_max = y_max.max((self.d * uk).abs());
                continue;
            }
            let last = x[n - 1];
            out_max = out_max.max(last.abs() + 2.0 * (self.d * uk).abs());
            y_max = y_max.max((last + self.d * uk).abs());
            let mut new = x.clone();
            for i in 0..n {
                let prev = if i > 0 { x[i - 1] } else { 0.0 };
                let terms = prev.abs() + (self.a[i] * last).abs() + (self.b[i] * uk).abs();
                let e = prev - self.a[i] * last + self.b[i] * uk;
                new[i] = x[i] + self.h * e;
                // |x_new| for the add; 7 h (terms) for E's products and sums (3), the product
                // by h (1) and the rounding of a_i, b_i (1) and h (1), with a margin
                eta[i] = eta[i].max(new[i].abs() + 7.0 * self.h * terms);
            }
            x = new;
        }
        let states: f64 = inj.iter().zip(&eta).map(|(l, e)| l * e).sum();
        // state rounding through the dynamics, the output's own two roundings and d's, and
        // the rounding of the input to single precision through the whole block
        eps * (states + out_max + y_max + l1_self * u_max)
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
        if q.relative_degree() < 1 {
            return Err(Error::InvalidValue(format!(
                "rho_q = {} in z: Q has a direct feedthrough, so d_hat[k] would need u[k], which the drive computes from d_hat[k]; design with rho_q >= 1 (c2d(q, Ts, 'zoh'), or design_q on the ZOH nominal)",
                q.relative_degree()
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

    /// A first-order bound on `max_k |d_hat_float[k] - d_hat_double[k]|` for the code
    /// generated with [`Real::Float`] run on `y`, `u_prev` (the same signals).
    ///
    /// Derivation (unit roundoff `u = 2^-24`): the single-precision block is the double one
    /// with an error `eta_k` injected into every state update and the output. In an update
    /// `x_i += h E`, `E = x_{i-1} - a_i x_{n-1} + b_i u`, with `T_i` the sum of the three terms'
    /// magnitudes: the two products and the two sums of `E` err by at most `3u T_i`, the
    /// product by `h` by `u h T_i`, the rounding of `a_i`, `b_i` to single precision by `u T_i`
    /// and of `h` by `u h T_i`; so `4u h T_i + 2u h T_i`, taken as `7u h T_i` for the
    /// second-order terms, and the add rounds by `u |x_i'|`: `|eta_i| <= u (|x_i'| + 7 h T_i)`.
    /// The error dynamics are the block's own, `e_{k+1} = Phi e_k + eta_k`, so the output error
    /// is at most `sum_i L_i max_k |eta_{k,i}|` with `L_i` the l1 norm of `C Phi^j e_i`. The
    /// output `x_{n-1} + d u` adds `u (|x_{n-1}| + 2 |d u| + |y|)`, and the input's own
    /// rounding to single precision `u ||G||_1 max |u|`. The two blocks' bounds add, with
    /// `u |d_hat|` for their sum. First order: products of roundings are dropped, which is
    /// safe while the bound is far below the signal.
    pub fn float_error_bound(&self, y: &[f64], u_prev: &[f64]) -> Result<f64> {
        self.run(y, u_prev)?; // the checks
        const LIMIT: usize = 50_000_000;
        let mut total = 0.0;
        let mut d_max = 0.0f64;
        for (sec, input) in [(&self.y, y), (&self.u, u_prev)] {
            let inj = sec.injection_l1(LIMIT)?;
            // ||G||_1 of the block: its direct term plus the response through B
            let l1_self = sec.d.abs()
                + sec
                    .b
                    .iter()
                    .zip(&inj)
                    .map(|(b, l)| (sec.h * b).abs() * l)
                    .sum::<f64>();
            total += sec.float_bound(input, l1_self, &inj);
        }
        for v in self.run(y, u_prev)? {
            d_max = d_max.max(v.abs());
        }
        Ok(total + f64::from(f32::EPSILON) / 2.0 * d_max)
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

    /// A Rust module (`no_std`, no allocation, `f64`) from the same statements: `State::new()`,
    /// `State::step(&mut self, y, u_prev) -> d_hat`.
    pub fn to_rust(&self) -> String {
        let (ny, nu) = self.n_states();
        let (ny, nu) = (ny.max(1), nu.max(1));
        let mut body = String::new();
        for (sec, x, u, out) in [
            (&self.y, "self.xy", "y", "gy"),
            (&self.u, "self.xu", "u_prev", "gu"),
        ] {
            body.push_str(&emit_statements(sec, x, u, out, Real::Double, "let"));
        }
        let body = body
            .replace("\n    ", "\n        ")
            .replacen("    ", "        ", 1);
        format!(
            "//! Disturbance observer generated by dobkit: d_hat[k] = (Q P_n^-1) y[k] - (Q z) u[k-1],\n\
             //! each block in the delta operator. `no_std`, no allocation.\n\
             #![allow(clippy::excessive_precision, clippy::unreadable_literal)]\n\n\
             /// The estimator's state.\n\
             #[derive(Clone, Copy, Debug, Default, PartialEq)]\n\
             pub struct State {{\n    xy: [f64; {ny}],\n    xu: [f64; {nu}],\n}}\n\n\
             impl State {{\n    \
             /// At rest.\n    \
             pub const fn new() -> Self {{\n        Self {{ xy: [0.0; {ny}], xu: [0.0; {nu}] }}\n    }}\n\n    \
             /// `d_hat` for this sample from the measurement `y` and the previous command.\n    \
             pub fn step(&mut self, y: f64, u_prev: f64) -> f64 {{\n{body}        gy + gu\n    }}\n}}\n"
        )
    }
}

fn emit_section(s: &Section, x: &str, u: &str, out: &str, real: Real) -> String {
    emit_statements(s, x, u, out, real, &format!("const {}", real.c_type()))
}

/// The statements of [`Section::step`] in C or Rust (`decl` declares a local: `const double`
/// or `let`): the same operations in the same order, so the code runs the kernel's
/// arithmetic.
fn emit_statements(s: &Section, x: &str, u: &str, out: &str, real: Real, decl: &str) -> String {
    let lit = |v: f64| real.literal(v);
    let n = s.n_states();
    let t = decl;
    if n == 0 {
        return format!("    {t} {out} = {} * {u};\n", lit(s.d));
    }
    let mut c = format!(
        "    {t} {out}_last = {x}[{}];\n    {t} {out} = {out}_last + {} * {u};\n",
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
    fn float_bound_is_linear_in_the_signals() {
        // every term of the bound is a magnitude of a linear filter's signals: doubling the
        // inputs doubles it (exactly, up to the rounding of the double run)
        let q = discrete_q(1e-3, 100.0, 2);
        let f = DobFilter::new(&q).unwrap();
        let y: Vec<f64> = (0..5000).map(|k| (k as f64 * 1e-2).sin()).collect();
        let u: Vec<f64> = (0..5000).map(|k| (k as f64 * 3e-2).cos()).collect();
        let b1 = f.float_error_bound(&y, &u).unwrap();
        let (y2, u2): (Vec<f64>, Vec<f64>) = (
            y.iter().map(|v| 2.0 * v).collect(),
            u.iter().map(|v| 2.0 * v).collect(),
        );
        let b2 = f.float_error_bound(&y2, &u2).unwrap();
        assert!(b1 > 0.0 && (b2 / b1 - 2.0).abs() <= 1e-12, "{b1} {b2}");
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
