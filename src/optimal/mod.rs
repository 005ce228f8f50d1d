//! Optimal Q filters: the paper's open step 5 (section 2.4) answered by optimisation.
//!
//! The structure of eqs. (18)-(22) fixes `n_i`, `rho_q` and `N_u`; what is free is the
//! denominator `F` (its `n_q` coefficients above `F(0) = 1`). The numerator `N_u R` then
//! follows linearly (eq. 21: `R = F / N_u mod v^n_i`), so on a frequency grid every
//! requirement reads `|A(x)| <= b |F(x)|` with `A`, `F` affine in the coefficients `x`:
//!
//! | requirement       | `A`                | bound           |
//! |-------------------|--------------------|-----------------|
//! | `|Q| <= b`        | `N_u R`            | `roll_off`, `q_peak` |
//! | `|1 - Q| <= b`    | `F - N_u R`        | `rejection`, `one_minus_peak` |
//! | `|W Q| < 1`       | `W N_u R`          | `weight` (section 2.4, robust stability) |
//! | `|Q P_n^-1| <= b` | `R D / N_s`        | `noise` (above a frequency) |
//!
//! The objective is the same kind of row with `b = t` minimised: the peaks of `Q` and `1 - Q`
//! (`min_peaks`, the paper's `||Q||` and `||1 - Q||`), or `|1 - Q|` at given frequencies
//! (`max_rejection`). `|F|` makes the rows non-convex; `socp.rs` replaces it by its tangent
//! minorant at the current `F`, which gives a second-order cone program whose every solution
//! meets the gridded requirements and improves the objective (the convex-concave procedure).
//! Each step is solved by clarabel (an interior-point conic solver in Rust).
//!
//! The grid is only the means: the result is verified with the exact peak gains
//! ([`crate::norm::peak_gain`], [`crate::norm::peak_gain_from`]), the frequencies where an
//! exact peak exceeds the gridded one are added to the grid and the iteration resumed, and the
//! report states the exact values and whether every requirement holds exactly. Stability of
//! `F` is kept on the grid (`Re(F / F_k) > 0`, the winding) and checked exactly (roots) at
//! every step. Continuous designs work in `s`, discrete ones in `delta = (z - 1)/dt`, with the
//! same algebra as [`crate::qfilter`].

mod runaway;
mod socp;

use num_complex::Complex64;

use crate::error::{Error, Result};
use crate::norm::{peak_gain, peak_gain_from, Peak};
use crate::poly::Poly;
use crate::qfilter::{design_q, timebase, Prototype, QFilter, QSpec, UnstableZeros};
use crate::tf::TransferFunction;
use socp::{Affine, Linear, Phase, Row};

/// What the design minimises.
#[derive(Clone, Debug, PartialEq)]
pub enum Objective {
    /// `max(||Q||_inf, ||1 - Q||_inf)`.
    MinPeaks,
    /// `max_k |1 - Q(j w_k)|` over the given frequencies (rad/s).
    MaxRejection(Vec<f64>),
}

/// The design's requirements; each is optional and they combine.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Requirements {
    /// `|1 - Q(j omega)| <= bound` for each `(omega, bound)`.
    pub rejection: Vec<(f64, f64)>,
    /// `|Q(j omega)| <= bound` for each `(omega, bound)`.
    pub roll_off: Vec<(f64, f64)>,
    /// `||Q||_inf <= gamma_1`.
    pub q_peak: Option<f64>,
    /// `||1 - Q||_inf <= gamma_2`.
    pub one_minus_peak: Option<f64>,
    /// `||W Q||_inf < 1` (robust stability against `|Delta| <= |W|`, section 2.4).
    pub weight: Option<TransferFunction>,
    /// `sup_{w >= omega} |Q P_n^-1(j w)| <= bound` for each `(omega, bound)`.
    pub noise: Vec<(f64, f64)>,
    /// Every pole of Q at least this fast, rad/s (its magnitude in `s`, or in `delta`): how
    /// quickly the disturbance estimate settles. It rules out the slow pole-zero pairs that
    /// lower `|1 - Q|` everywhere above them.
    pub slowest_pole: Option<f64>,
}

/// The design problem of [`optimal_q`].
#[derive(Clone, Debug, PartialEq)]
pub struct OptimalSpec {
    /// `n_i` (eq. 19), >= 1.
    pub integrators: usize,
    /// `rho_q`; `None` means `rho_p`.
    pub relative_degree: Option<usize>,
    /// `n_q`; `None` means eq. (22)'s `n_i + rho_q + n_u - 1` (the only order built).
    pub order: Option<usize>,
    /// The `N_u` selection.
    pub unstable_zeros: UnstableZeros,
    /// Computation delay in samples (discrete designs).
    pub delay: usize,
    /// What is minimised.
    pub objective: Objective,
    /// The requirements.
    pub requirements: Requirements,
    /// Grid points (log-spaced, before the requirement frequencies are added).
    pub grid: usize,
    /// Convex steps at most, over all phases and refinements.
    pub max_iter: usize,
}

impl Default for OptimalSpec {
    fn default() -> Self {
        Self {
            integrators: 1,
            relative_degree: None,
            order: None,
            unstable_zeros: UnstableZeros::Auto,
            delay: 0,
            objective: Objective::MinPeaks,
            requirements: Requirements::default(),
            grid: 200,
            max_iter: 300,
        }
    }
}

/// The kind of a requirement in the report.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// `|1 - Q(j omega)| <= bound`.
    Rejection,
    /// `|Q(j omega)| <= bound`.
    RollOff,
    /// `||Q|| <= bound`.
    QPeak,
    /// `||1 - Q|| <= bound`.
    OneMinusPeak,
    /// `||W Q|| < 1`.
    Weight,
    /// `sup_{w >= omega} |Q P_n^-1| <= bound`.
    Noise,
    /// `min |pole| >= bound`.
    SlowestPole,
}

impl Kind {
    /// The requirement's keyword.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Rejection => "rejection",
            Kind::RollOff => "roll_off",
            Kind::QPeak => "q_peak",
            Kind::OneMinusPeak => "one_minus_peak",
            Kind::Weight => "weight",
            Kind::Noise => "noise",
            Kind::SlowestPole => "slowest_pole",
        }
    }

    fn describe(self, omega: f64, bound: f64) -> String {
        match self {
            Kind::Rejection => format!("rejection |1 - Q(j {omega})| <= {bound}"),
            Kind::RollOff => format!("roll_off |Q(j {omega})| <= {bound}"),
            Kind::QPeak => format!("q_peak ||Q|| <= {bound}"),
            Kind::OneMinusPeak => format!("one_minus_peak ||1 - Q|| <= {bound}"),
            Kind::Weight => "weight ||W Q|| < 1".to_string(),
            Kind::Noise => format!("noise |Q P_n^-1(j w)| <= {bound} for w >= {omega}"),
            Kind::SlowestPole => format!("slowest_pole min |p| >= {bound}"),
        }
    }
}

/// One requirement checked exactly on the result.
#[derive(Clone, Debug, PartialEq)]
pub struct Check {
    /// Which requirement.
    pub kind: Kind,
    /// Its frequency (rad/s): the given one, or where the exact peak is (`inf` at infinity).
    pub omega: f64,
    /// The bound (1 for the weight).
    pub bound: f64,
    /// The exact value on the result.
    pub value: f64,
    /// `value <= bound` (`< 1` for the weight, `value >= bound` for the slowest pole).
    pub holds: bool,
    /// The requirement limits the design: `value` within 1e-4 of the bound.
    pub active: bool,
}

/// What [`optimal_q`] did and what the result is, exactly.
#[derive(Clone, Debug, PartialEq)]
pub struct Report {
    /// The objective on the result, exact (peak gains, or `|1 - Q|` at the frequencies).
    pub objective: f64,
    /// The objective on the final grid.
    pub grid_objective: f64,
    /// The exact objective of the prototype the iteration started from.
    pub initial_objective: f64,
    /// Whether that prototype meets every requirement exactly.
    pub initial_feasible: bool,
    /// That prototype.
    pub initial: Start,
    /// `||Q||_inf` exactly, and where.
    pub q_peak: Peak,
    /// `||1 - Q||_inf` exactly, and where.
    pub one_minus_peak: Peak,
    /// Every requirement, checked exactly.
    pub checks: Vec<Check>,
    /// Convex steps taken (each one clarabel solve).
    pub iterations: usize,
    /// Times frequencies were added to the grid from the exact check.
    pub refinements: usize,
    /// Grid points at the end.
    pub grid_points: usize,
    /// The iteration stopped because a step no longer improved the objective (not the limit).
    pub converged: bool,
    /// Every requirement holds exactly, F is strictly stable and the iteration converged to a
    /// stationary point: the certificate.
    pub certified: bool,
}

/// The plant's numerator data the rows need, in the scaled design variable `sigma = v / w0`.
struct Structure {
    base: QFilter,
    dt: Option<f64>,
    w0: f64,
    n: usize,
    n_i: usize,
    nu: Poly,
    /// `R_k` for `k < n_i` as affine functions of `x` (`R_0 = 1`).
    r: Vec<(f64, Vec<f64>)>,
    d: Poly,
    ns: Poly,
    /// Q P_n^-1 tends to a nonzero constant at `w -> inf` (continuous, `rho_q = rho_p`).
    noise_at_inf: Option<f64>,
}

impl Structure {
    fn new(base: QFilter, w0: f64) -> Result<Self> {
        let n = base.order();
        let n_i = base.integrators();
        let nu = base.nu_poly().scale_var(w0)?;
        let (ns_v, d_v) = base.design_plant();
        let (ns, d) = (ns_v.scale_var(w0)?, d_v.scale_var(w0)?);
        let nuc = nu.coeffs();
        let mut r: Vec<(f64, Vec<f64>)> = Vec::with_capacity(n_i);
        for k in 0..n_i {
            // R_k = phi_k - sum_{j=1..k} nu_j R_{k-j}, phi_0 = 1, phi_k = x_{k-1}
            let (mut c, mut g) = if k == 0 {
                (1.0, vec![0.0; n])
            } else {
                let mut g = vec![0.0; n];
                g[k - 1] = 1.0;
                (0.0, g)
            };
            for j in 1..=k.min(nu.degree()) {
                let (rc, rg) = &r[k - j];
                c -= nuc[j] * rc;
                for (gi, ri) in g.iter_mut().zip(rg) {
                    *gi -= nuc[j] * ri;
                }
            }
            r.push((c, g));
        }
        let rho_p = d.degree() - nu.degree() - ns.degree();
        let noise_at_inf =
            (base.dt().is_none() && base.relative_degree() == rho_p).then(|| d.leading() / ns.leading());
        Ok(Self {
            dt: base.dt(),
            base,
            w0,
            n,
            n_i,
            nu,
            r,
            d,
            ns,
            noise_at_inf,
        })
    }

    /// `sigma` at `omega` rad/s.
    fn sigma(&self, omega: f64) -> Complex64 {
        match self.dt {
            None => Complex64::new(0.0, omega / self.w0),
            Some(dt) => crate::tf::delta_on_circle(omega * dt, dt) / self.w0,
        }
    }

    /// `(F, R, N_u)` at `omega`: `F` and `R` affine in `x`, `N_u` a number.
    fn at(&self, omega: f64) -> (Affine, Affine, Complex64) {
        self.at_sigma(self.sigma(omega))
    }

    /// `(F, R, N_u)` at a point `s` of the scaled design variable.
    fn at_sigma(&self, s: Complex64) -> (Affine, Affine, Complex64) {
        let mut pw = Vec::with_capacity(self.n + 1);
        let mut acc = Complex64::new(1.0, 0.0);
        for _ in 0..=self.n {
            pw.push(acc);
            acc *= s;
        }
        let f = Affine {
            c: Complex64::new(1.0, 0.0),
            a: pw[1..].to_vec(),
        };
        let mut r = Affine {
            c: Complex64::new(0.0, 0.0),
            a: vec![Complex64::new(0.0, 0.0); self.n],
        };
        for (k, (c, g)) in self.r.iter().enumerate() {
            r.c += pw[k] * c;
            for (ai, gi) in r.a.iter_mut().zip(g) {
                *ai += pw[k] * gi;
            }
        }
        (f, r, self.nu.eval_complex(s))
    }

    /// `F(sigma)` from `x`.
    fn f_poly(&self, x: &[f64]) -> Result<Poly> {
        let mut c = vec![1.0];
        c.extend_from_slice(x);
        Poly::new(c)
    }

    /// The roots of `F` in the design variable `v = w0 sigma`, or `None` when one is not
    /// strictly stable or slower than `slowest` (rad/s).
    fn stable_poles(&self, x: &[f64], slowest: f64) -> Result<Option<Vec<Complex64>>> {
        let roots = self.f_poly(x)?.roots()?;
        let poles: Vec<Complex64> = roots.iter().map(|&r| r * self.w0).collect();
        Ok(poles
            .iter()
            .all(|&p| p.is_finite() && self.base.is_stable_pole(p) && p.norm() >= slowest)
            .then_some(poles))
    }

    /// The Q filter of `x`.
    fn filter(&self, x: &[f64]) -> Result<QFilter> {
        let f: Vec<f64> = std::iter::once(1.0)
            .chain(
                x.iter()
                    .enumerate()
                    .map(|(k, v)| v / self.w0.powi(k as i32 + 1)),
            )
            .collect();
        replace_denominator(&self.base, Poly::new(f)?)
    }

    /// `x` of a designed Q (its denominator in sigma).
    fn x_of(&self, q: &QFilter) -> Vec<f64> {
        q.tf().den().coeffs()[1..]
            .iter()
            .enumerate()
            .map(|(k, v)| v * self.w0.powi(k as i32 + 1))
            .collect()
    }
}

/// What a row measures.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(u8)]
enum Measure {
    Q,
    OneMinusQ,
    WeightedQ,
    Noise,
}

/// A requirement as the iteration sees it.
#[derive(Clone, Debug)]
struct Group {
    kind: Kind,
    omega: f64,
    bound: f64,
}

/// Grid data: the frequencies, and for each the affine `F`, `R` and the numbers the rows need.
#[derive(Default)]
struct Grid {
    omega: Vec<f64>,
    fs: Vec<Affine>,
    rs: Vec<Affine>,
    nus: Vec<Complex64>,
}

impl Grid {
    fn push(&mut self, st: &Structure, omega: f64) {
        let (f, r, nu) = st.at(omega);
        self.omega.push(omega);
        self.fs.push(f);
        self.rs.push(r);
        self.nus.push(nu);
    }

    /// The affine `A` of `measure` at point `p`.
    fn a(&self, st: &Structure, w: Option<&TransferFunction>, p: usize, m: Measure) -> Affine {
        let r = &self.rs[p];
        let nu = self.nus[p];
        match m {
            Measure::Q => r.scaled(nu),
            Measure::OneMinusQ => r.scaled(-nu).plus(&self.fs[p]),
            Measure::WeightedQ => {
                let wv = w
                    .map(|w| w.frequency_response(&[self.omega[p]]).map(|v| v[0]))
                    .and_then(|r| r.ok())
                    .unwrap_or(Complex64::new(0.0, 0.0));
                r.scaled(nu * wv)
            }
            Measure::Noise => {
                let s = st.sigma(self.omega[p]);
                r.scaled(st.d.eval_complex(s) / st.ns.eval_complex(s))
            }
        }
    }
}

/// Largest `|A| / |F|` per row at `x`, and the objective / violation they give.
fn evaluate(grid: &Grid, rows: &[Row], x: &[f64]) -> (f64, f64, Vec<f64>) {
    let mut t: f64 = 0.0;
    let mut e = f64::NEG_INFINITY;
    let mut per_row = Vec::with_capacity(rows.len());
    for r in rows {
        let v = r.a.eval(x).norm() / grid.fs[r.point].eval(x).norm();
        per_row.push(v);
        match r.bound {
            None => t = t.max(v),
            Some(b) => e = e.max(v / b - 1.0),
        }
    }
    (t, e, per_row)
}

/// The rows a step includes: every point requirement, and of each function of frequency the
/// grid's local maxima within 80 % of their bound (or of the objective) with two neighbours
/// on each side. The rest cannot become the largest without the full evaluation after the
/// step noticing; then the step is redone with every row (`all`).
fn active_rows(
    rows: &[Row],
    per_row: &[f64],
    t: f64,
    groups: &[Group],
    omega: &[f64],
    all: bool,
) -> Vec<bool> {
    if all {
        return vec![true; rows.len()];
    }
    let mut active = vec![false; rows.len()];
    let mut series: std::collections::BTreeMap<(usize, u8), Vec<usize>> = Default::default();
    for (i, r) in rows.iter().enumerate() {
        let point =
            r.group != OBJECTIVE && matches!(groups[r.group].kind, Kind::Rejection | Kind::RollOff);
        if point {
            active[i] = true;
        } else {
            series.entry((r.group, r.series)).or_default().push(i);
        }
    }
    for idx in series.values_mut() {
        idx.sort_by(|&a, &b| omega[rows[a].point].total_cmp(&omega[rows[b].point]));
        let v = |k: usize| per_row[idx[k]];
        for k in 0..idx.len() {
            let level = rows[idx[k]].bound.unwrap_or(t);
            let left = if k > 0 { v(k - 1) } else { f64::NEG_INFINITY };
            let right = if k + 1 < idx.len() {
                v(k + 1)
            } else {
                f64::NEG_INFINITY
            };
            if v(k) >= 0.8 * level && v(k) >= left && v(k) >= right {
                for j in k.saturating_sub(2)..(k + 3).min(idx.len()) {
                    active[idx[j]] = true;
                }
            }
        }
    }
    active
}

fn check_pairs(what: &str, pairs: &[(f64, f64)], nyquist: f64) -> Result<()> {
    for &(w, b) in pairs {
        if !(w.is_finite() && w > 0.0 && w < nyquist) {
            let below = if nyquist.is_finite() {
                format!(" and below the Nyquist frequency {nyquist:e} rad/s")
            } else {
                String::new()
            };
            return Err(Error::InvalidValue(format!(
                "{what}: the frequency must be finite and > 0{below}, got {w}"
            )));
        }
        if !(b.is_finite() && b > 0.0) {
            return Err(Error::InvalidValue(format!(
                "{what}: the bound at omega = {w} must be finite and > 0, got {b}"
            )));
        }
    }
    Ok(())
}

/// Chooses Q's denominator for `plant` by [`OptimalSpec`]: see the module documentation.
///
/// Errors: the structural ones of [`design_q`]; `InvalidValue` for bad frequencies, bounds or
/// a problem without an optimum (no frequency requirement at all, or a design that runs away:
/// a pole leaving the frequency range because nothing bounds the roll-off); `Infeasible`
/// naming the requirement and by how much it is missed, when it provably cannot hold (closed
/// forms: `Q(0) = 1`, `Q(j inf) = 0`) or no design of this structure meeting it was found.
pub fn optimal_q(plant: &TransferFunction, spec: &OptimalSpec) -> Result<(QFilter, Report)> {
    let mut pb = Problem::new(plant, spec)?;
    let starts = pb.starts(plant, spec)?;
    let prototypes: Vec<(Vec<f64>, Start)> = starts.clone();
    let (x1, initial) = pb.feasible_start(starts)?;
    let x0 = prototypes
        .iter()
        .find(|(_, s)| *s == initial)
        .map(|(x, _)| x.clone())
        .expect("the start is one of the prototypes");
    let (x, converged) = pb.solve(x1)?;
    if !converged {
        runaway::check_trend(&pb.extremes, pb.span, pb.st.w0)?;
    }
    pb.report(&x, &x0, initial, converged)
}

/// The Q of `spec`'s structure for `plant` with the denominator `f` (in the design variable,
/// `s` or `delta`, ascending, `f(0) = 1`, degree `n_q`): the numerator follows by eq. (21).
/// This is how an optimised Q is rebuilt (its pickle), bit for bit.
pub fn q_with_denominator(plant: &TransferFunction, spec: &QSpec, f: Poly) -> Result<QFilter> {
    let base = design_q(
        plant,
        &QSpec {
            cutoff: Some(1.0),
            prototype: Prototype::Binomial,
            ..spec.clone()
        },
    )?;
    if f.degree() != base.order() || f.coeffs()[0] != 1.0 {
        return Err(Error::InvalidValue(format!(
            "the denominator must have degree n_q = {} and constant term 1, got degree {} and \
             constant term {}",
            base.order(),
            f.degree(),
            f.coeffs()[0]
        )));
    }
    replace_denominator(&base, f)
}

/// `base` with the denominator `f`; its poles from `f`'s roots in `f`'s own frequency scale.
fn replace_denominator(base: &QFilter, f: Poly) -> Result<QFilter> {
    let w = crate::poly::freq_scale(&f);
    let roots: Vec<Complex64> = f.scale_var(w)?.roots()?.iter().map(|r| r * w).collect();
    let poles = crate::qfilter::conjugate_closed(&roots, 1e-9)?;
    base.with_denominator(f, poles)
}

/// The gridded problem and the iteration's state.
struct Problem<'a> {
    st: Structure,
    grid: Grid,
    rows: Vec<Row>,
    linear: Vec<Linear>,
    groups: Vec<Group>,
    objective: &'a Objective,
    weight: Option<&'a TransferFunction>,
    max_iter: usize,
    iterations: usize,
    refinements: usize,
    /// Pole magnitudes (in sigma) beyond which the design is running away.
    span: (f64, f64),
    /// `slowest_pole` (rad/s; 0 without), and `F` on its circle for the winding rows.
    slowest: f64,
    /// The grid grows by refinement up to this many points.
    max_points: usize,
    circle: Vec<Affine>,
    /// `(min |pole|, max |pole|)` of F (in sigma) after each phase II step: a design that
    /// stops at `max_iter` with a pole still running towards 0 or infinity is ill-posed.
    extremes: Vec<(f64, f64)>,
}

/// Refinements of the grid at most (each adds the frequencies of the exact peaks).
const MAX_REFINEMENTS: usize = 24;

impl<'a> Problem<'a> {
    fn new(plant: &TransferFunction, spec: &'a OptimalSpec) -> Result<Self> {
        let req = &spec.requirements;
        let freqs = validate(plant, spec)?;
        let w0 = {
            let lo = freqs.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = freqs.iter().copied().fold(0.0, f64::max);
            (lo * hi).sqrt()
        };
        let base = design_q(plant, &prototype_spec(spec, w0, Prototype::Binomial))?;
        if let Some(o) = spec.order {
            if o != base.order() {
                return Err(Error::InvalidValue(format!(
                    "order = {o}: with n_i = {}, rho_q = {} and n_u = {} eq. (22) gives n_q = \
                     {}; optimal_q chooses the poles of that structure (higher orders with free \
                     numerator coefficients are not built)",
                    base.integrators(),
                    base.relative_degree(),
                    base.n_u(),
                    base.order()
                )));
            }
        }
        if plant.dt().is_none() && base.relative_degree() == 0 {
            return Err(Error::InvalidValue(
                "optimal_q needs rho_q >= 1 in continuous time (a biproper Q has |Q(j inf)| != \
                 0, which would decide the peaks); pass relative_degree >= 1"
                    .into(),
            ));
        }
        infeasible_by_closed_form(req, plant.dt().is_some(), base.relative_degree())?;
        let st = Structure::new(base, w0)?;

        let mut groups = Vec::new();
        let mut group = |kind, omega, bound| groups.push(Group { kind, omega, bound });
        for &(w, b) in &req.rejection {
            group(Kind::Rejection, w, b);
        }
        for &(w, b) in &req.roll_off {
            group(Kind::RollOff, w, b);
        }
        if let Some(b) = req.q_peak {
            group(Kind::QPeak, 0.0, b);
        }
        if let Some(b) = req.one_minus_peak {
            group(Kind::OneMinusPeak, 0.0, b);
        }
        if req.weight.is_some() {
            group(Kind::Weight, 0.0, 1.0);
        }
        for &(w, b) in &req.noise {
            group(Kind::Noise, w, b);
        }
        if let Some(b) = req.slowest_pole {
            group(Kind::SlowestPole, 0.0, b);
        }

        // The log grid spans the requirement frequencies 30x beyond each side (to pi/dt), with
        // the requirement frequencies themselves and a few points above each noise corner.
        let nyquist = plant
            .dt()
            .map_or(f64::INFINITY, |dt| std::f64::consts::PI / dt);
        let lo = freqs.iter().copied().fold(w0, f64::min) / 30.0;
        let hi = (freqs.iter().copied().fold(w0, f64::max) * 30.0).min(nyquist);
        let mut omegas: Vec<f64> = (0..spec.grid)
            .map(|k| lo * (hi / lo).powf(k as f64 / (spec.grid - 1) as f64))
            .collect();
        omegas.extend(&freqs);
        for &(wf, _) in &req.noise {
            omegas.extend((0..8).map(|k| wf * (hi / wf).max(1.0).powf(k as f64 / 8.0)));
        }
        omegas.sort_by(f64::total_cmp);
        omegas.dedup();

        // noise at w -> inf (continuous, rho_q = rho_p): |R_top c_inf| <= b x_nq, linear
        let mut linear = Vec::new();
        if let Some(c_inf) = st.noise_at_inf {
            let (rc, rg) = &st.r[st.n_i - 1];
            for &(_, b) in &req.noise {
                for sign in [1.0, -1.0] {
                    let mut g: Vec<f64> = rg.iter().map(|v| -sign * c_inf * v / b).collect();
                    g[st.n - 1] += 1.0 - socp::TIGHTEN;
                    linear.push(Linear {
                        g,
                        h: -sign * c_inf * rc / b,
                    });
                }
            }
        }
        // (a discrete Q's poles cannot run fast: every stable one has |delta| < 2/dt)
        let span = (
            lo / w0 / 10.0,
            if plant.dt().is_some() {
                f64::INFINITY
            } else {
                hi / w0 * 10.0
            },
        );
        let slowest = req.slowest_pole.unwrap_or(0.0);
        // the upper half of the circle |v| = slowest (F is real: the lower half is its mirror)
        let circle = (0..64)
            .filter(|_| slowest > 0.0)
            .map(|k| {
                let th = std::f64::consts::PI * k as f64 / 63.0;
                st.at_sigma(Complex64::from_polar(slowest / w0, th)).0
            })
            .collect();
        let mut pb = Problem {
            st,
            grid: Grid::default(),
            rows: Vec::new(),
            linear,
            groups,
            objective: &spec.objective,
            weight: req.weight.as_ref(),
            max_iter: spec.max_iter,
            iterations: 0,
            refinements: 0,
            span,
            slowest,
            max_points: 20 * spec.grid,
            circle,
            extremes: Vec::new(),
        };
        pb.add_points(&omegas);
        Ok(pb)
    }

    /// Adds grid points and their rows.
    fn add_points(&mut self, omegas: &[f64]) {
        for &w in omegas {
            self.grid.push(&self.st, w);
            let p = self.grid.omega.len() - 1;
            let mut add = |m: Measure, bound: Option<f64>, group: usize| {
                self.rows.push(Row {
                    point: p,
                    a: self.grid.a(&self.st, self.weight, p, m),
                    bound,
                    group,
                    series: m as u8,
                })
            };
            match self.objective {
                Objective::MinPeaks => {
                    add(Measure::Q, None, OBJECTIVE);
                    add(Measure::OneMinusQ, None, OBJECTIVE);
                }
                Objective::MaxRejection(at) if at.contains(&w) => {
                    add(Measure::OneMinusQ, None, OBJECTIVE)
                }
                Objective::MaxRejection(_) => {}
            }
            for (g, grp) in self.groups.iter().enumerate() {
                let b = Some(grp.bound);
                match grp.kind {
                    Kind::Rejection if grp.omega == w => add(Measure::OneMinusQ, b, g),
                    Kind::RollOff if grp.omega == w => add(Measure::Q, b, g),
                    Kind::QPeak => add(Measure::Q, b, g),
                    Kind::OneMinusPeak => add(Measure::OneMinusQ, b, g),
                    Kind::Weight => add(Measure::WeightedQ, b, g),
                    Kind::Noise if w >= grp.omega => add(Measure::Noise, b, g),
                    _ => {}
                }
            }
        }
    }

    /// Candidate starts: binomial, Butterworth and spread real-pole prototypes (poles a
    /// decade apart) over the grid's cutoffs, ranked by violation first and objective second;
    /// up to four, of different prototypes or cutoffs at least a factor 2 apart.
    fn starts(
        &self,
        plant: &TransferFunction,
        spec: &OptimalSpec,
    ) -> Result<Vec<(Vec<f64>, Start)>> {
        let (lo, hi) = (
            self.grid.omega[0] * 3.0,
            self.grid.omega.last().copied().unwrap_or(1.0) / 3.0,
        );
        let cuts = 61;
        let mut all: Vec<(f64, f64, Vec<f64>, Start)> = Vec::new();
        for k in 0..cuts {
            let c = lo * (hi / lo).powf(k as f64 / (cuts - 1) as f64);
            // real poles a decade apart about the cutoff: starts far from the two classics
            let n = self.st.n;
            let spread = (0..n)
                .map(|k| Complex64::new(-c * 10f64.powf(k as f64 - (n as f64 - 1.0) / 2.0), 0.0))
                .collect();
            for (name, proto) in [
                ("binomial", Prototype::Binomial),
                ("butterworth", Prototype::Butterworth),
                ("spread real-pole", Prototype::Poles(spread)),
            ] {
                let Ok(q) = design_q(plant, &prototype_spec(spec, c, proto)) else {
                    continue;
                };
                let x = self.st.x_of(&q);
                if !x.iter().all(|v| v.is_finite())
                    || self.st.stable_poles(&x, self.slowest)?.is_none()
                {
                    continue;
                }
                let (t, e, _) = evaluate(&self.grid, &self.rows, &x);
                let e = e.max(-1e-3); // clearly feasible starts rank by objective
                all.push((
                    e,
                    t,
                    x,
                    Start {
                        prototype: name,
                        cutoff: c,
                    },
                ));
            }
        }
        all.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
        let mut out: Vec<(Vec<f64>, Start)> = Vec::new();
        for (_, _, x, st) in all {
            let distinct = out.iter().all(|(_, o)| {
                o.prototype != st.prototype || (o.cutoff / st.cutoff).ln().abs() >= 2f64.ln()
            });
            if distinct && out.len() < 4 {
                out.push((x, st));
            }
        }
        if out.is_empty() {
            return Err(Error::Numerical(
                "optimal Q: no prototype could start the iteration".into(),
            ));
        }
        Ok(out)
    }

    /// Phase I from each start in turn until one reaches the gridded requirements: the
    /// feasible point and its start, or the `Infeasible` error of the closest attempt.
    fn feasible_start(&mut self, starts: Vec<(Vec<f64>, Start)>) -> Result<(Vec<f64>, Start)> {
        let mut closest: Option<(f64, Vec<f64>, Start)> = None;
        let bounded = self.rows.iter().any(|r| r.bound.is_some());
        for (x, start) in starts {
            let (_, e, _) = evaluate(&self.grid, &self.rows, &x);
            if !bounded || e <= 0.0 {
                return Ok((x, start));
            }
            let (xf, stop) = self.iterate(x, Phase::Feasibility)?;
            let (_, e, _) = evaluate(&self.grid, &self.rows, &xf);
            if e <= 0.0 {
                return Ok((xf, start));
            }
            if closest.as_ref().map_or(true, |c| e < c.0) {
                closest = Some((e, xf, start));
            }
            if stop == Stop::Budget {
                break;
            }
        }
        let (e, x, start) = closest.expect("at least one start");
        if self.iterations >= self.max_iter {
            return Err(Error::Numerical(format!(
                "optimal Q: max_iter = {} convex steps ran out before the requirements were met \
                 (the closest design so far misses them by {:.3e} relative); raise max_iter",
                self.max_iter, e
            )));
        }
        Err(self.infeasible(&x, e, start))
    }

    /// Phases I and II with grid refinement until the exact peaks are on the grid. Returns
    /// the point and whether phase II ended at a stationary point.
    fn solve(&mut self, mut x: Vec<f64>) -> Result<(Vec<f64>, bool)> {
        loop {
            let (_, e, _) = evaluate(&self.grid, &self.rows, &x);
            if e > 0.0 {
                x = self.iterate(x, Phase::Feasibility)?.0;
                let (_, e, _) = evaluate(&self.grid, &self.rows, &x);
                if e > 0.0 {
                    // a feasible point was found before this refinement: the result is
                    // reported uncertified (with its exact values), not infeasible
                    return Ok((x, false));
                }
            }
            let (xn, stop) = self.iterate(x, Phase::Objective)?;
            x = xn;
            let refine =
                stop == Stop::Resume || !self.missing_points(&x, Phase::Objective)?.is_empty();
            if !refine || self.refinements >= MAX_REFINEMENTS || self.iterations >= self.max_iter {
                return Ok((x, stop == Stop::Stalled));
            }
            self.refinements += 1;
            let pts = self.missing_points(&x, Phase::Objective)?;
            self.add_points(&pts);
        }
    }

    /// Convex steps from `x` until the phase's measure stalls, phase I reaches the
    /// requirements, the step budget runs out, the solver fails, or (phase II) a grid
    /// refinement leaves a bound violated.
    fn iterate(&mut self, mut x: Vec<f64>, phase: Phase) -> Result<(Vec<f64>, Stop)> {
        let measure = |t: f64, e: f64| if phase == Phase::Objective { t } else { e };
        let (t0, e0, _) = evaluate(&self.grid, &self.rows, &x);
        let mut m = measure(t0, e0);
        let (mut stall, mut all) = (0, false);
        while self.iterations < self.max_iter {
            if phase == Phase::Feasibility && m <= -socp::TIGHTEN {
                return Ok((x, Stop::Stalled));
            }
            self.iterations += 1;
            let (t, e, per_row) = evaluate(&self.grid, &self.rows, &x);
            let level = if phase == Phase::Objective {
                t
            } else {
                1.0 + e
            };
            let active = active_rows(
                &self.rows,
                &per_row,
                level,
                &self.groups,
                &self.grid.omega,
                all,
            );
            let step = socp::step(
                &self.grid.fs,
                &self.circle,
                &self.rows,
                &active,
                &per_row,
                &self.linear,
                &x,
                level,
                self.st.n - 1,
                phase,
            )?;
            let Some(xn) = step else {
                if all {
                    return Ok((x, Stop::Solver));
                }
                all = true; // retry with every row
                continue;
            };
            let Some(xn) = self.backtrack(&x, xn, phase, measure)? else {
                if all {
                    return Ok((x, Stop::Stalled)); // no step improves: stationary on the grid
                }
                all = true;
                continue;
            };
            let (tn, en, _) = evaluate(&self.grid, &self.rows, &xn);
            let mn = measure(tn, en);
            stall = if m - mn <= 1e-7 * (1.0 + m.abs()) {
                stall + 1
            } else {
                0
            };
            x = xn;
            m = mn;
            all = false;
            let poles = self.st.f_poly(&x)?.roots()?;
            if phase == Phase::Objective {
                self.extremes.push(runaway::extremes(&poles));
            }
            if let Err(e) = runaway::check_span(&poles, self.span, self.st.w0) {
                if phase == Phase::Feasibility {
                    // lost while looking for a feasible point: the requirements' verdict
                    return Ok((x, Stop::Stalled));
                }
                return Err(e);
            }
            // learn the exact peaks as the iteration goes: phase II converges once, and phase
            // I cannot hide a resonance between grid points
            let pts = self.missing_points(&x, phase)?;
            if !pts.is_empty() {
                self.add_points(&pts);
                let (tn, en, _) = evaluate(&self.grid, &self.rows, &x);
                m = measure(tn, en);
                stall = 0;
                if phase == Phase::Objective && en > 0.0 {
                    return Ok((x, Stop::Resume));
                }
            }
            if stall >= 3 {
                return Ok((x, Stop::Stalled));
            }
        }
        Ok((x, Stop::Budget))
    }

    /// Backtracks from `xn` towards `x` (the step's segment lies in the convex inner set of
    /// the rows it used) until F is strictly stable, the measure is no worse than at `x` and,
    /// in phase II, every bounded row of the grid still holds (the step may have left some
    /// out).
    fn backtrack(
        &self,
        x: &[f64],
        xn: Vec<f64>,
        phase: Phase,
        measure: impl Fn(f64, f64) -> f64,
    ) -> Result<Option<Vec<f64>>> {
        let (t0, e0, _) = evaluate(&self.grid, &self.rows, x);
        let before = measure(t0, e0);
        let e_max = e0.max(0.0);
        let mut theta = 1.0;
        for _ in 0..20 {
            let cand: Vec<f64> = x
                .iter()
                .zip(&xn)
                .map(|(a, b)| a + theta * (b - a))
                .collect();
            if self.st.stable_poles(&cand, self.slowest)?.is_some() {
                let (t, e, _) = evaluate(&self.grid, &self.rows, &cand);
                let held = phase == Phase::Feasibility || e <= e_max;
                if held && measure(t, e) <= before + 1e-12 * (1.0 + before.abs()) {
                    return Ok(Some(cand));
                }
            }
            theta *= 0.5;
        }
        Ok(None)
    }

    /// Frequencies where an exact peak of a peak-type row is above what the grid sees: for a
    /// bound, within a tenth of [`socp::TIGHTEN`] of it; for the objective, above the grid's
    /// by 1e-6.
    fn missing_points(&self, x: &[f64], phase: Phase) -> Result<Vec<f64>> {
        if self.grid.omega.len() > self.max_points {
            return Ok(Vec::new());
        }
        let q = self.st.filter(x)?;
        let mut kinds: Vec<(Measure, usize)> = Vec::new();
        if *self.objective == Objective::MinPeaks && phase == Phase::Objective {
            kinds.push((Measure::Q, OBJECTIVE));
            kinds.push((Measure::OneMinusQ, OBJECTIVE));
        }
        for (g, grp) in self.groups.iter().enumerate() {
            match grp.kind {
                Kind::QPeak => kinds.push((Measure::Q, g)),
                Kind::OneMinusPeak => kinds.push((Measure::OneMinusQ, g)),
                Kind::Weight => kinds.push((Measure::WeightedQ, g)),
                Kind::Noise => kinds.push((Measure::Noise, g)),
                _ => {}
            }
        }
        let (_, _, per_row) = evaluate(&self.grid, &self.rows, x);
        let mut out = Vec::new();
        for (m, g) in kinds {
            let from = if g == OBJECTIVE {
                0.0
            } else {
                self.groups[g].omega
            };
            let exact = measure_peak(&q, m, self.weight, from)?;
            let on_grid = self
                .rows
                .iter()
                .zip(&per_row)
                .filter(|(r, _)| r.group == g)
                .map(|(_, v)| *v)
                .fold(0.0, f64::max);
            // phase II: a bound must hold exactly; the objective's (and in phase I, where the
            // bounds are still violated, a bound's) grid value need only be close
            let short = if g == OBJECTIVE || phase == Phase::Feasibility {
                exact.gain > on_grid * (1.0 + 1e-6)
            } else {
                exact.gain > self.groups[g].bound * (1.0 - socp::TIGHTEN / 10.0)
            };
            // (DC and infinity are fixed by the structure: Q(0) = 1, and the limits at w -> inf
            // are the linear rows')
            let inner = exact.omega.is_finite() && exact.omega > 0.0;
            if inner && short && !self.grid.omega.contains(&exact.omega) {
                // a patch around the peak: the next steps move it, and a lightly damped peak
                // would otherwise slip between single added points
                let nyquist = self
                    .st
                    .dt
                    .map_or(f64::INFINITY, |dt| std::f64::consts::PI / dt);
                out.extend(
                    (-4..=4)
                        .map(|k| (exact.omega * 10f64.powf(0.002 * k as f64)).min(nyquist))
                        .filter(|w| !self.grid.omega.contains(w)),
                );
            }
        }
        out.sort_by(f64::total_cmp);
        out.dedup();
        Ok(out)
    }

    /// The `Infeasible` error after phase I stalled: the requirement missed by most.
    fn infeasible(&self, x: &[f64], e: f64, initial: Start) -> Error {
        // the requirement missed by most, by its exact value (the grid's if that fails)
        let exact = self.st.filter(x).and_then(|q| self.checks(&q)).ok();
        let ratio_of = |c: &Check| {
            if c.kind == Kind::SlowestPole {
                c.bound / c.value
            } else {
                c.value / c.bound
            }
        };
        let worst = exact.as_ref().and_then(|checks| {
            checks
                .iter()
                .enumerate()
                .max_by(|a, b| ratio_of(a.1).total_cmp(&ratio_of(b.1)))
                .map(|(g, c)| (g, ratio_of(c), c.value))
        });
        let worst = worst.or_else(|| {
            let (_, _, per_row) = evaluate(&self.grid, &self.rows, x);
            self.rows
                .iter()
                .zip(&per_row)
                .filter_map(|(r, v)| r.bound.map(|b| (r.group, v / b, *v)))
                .max_by(|a, b| a.1.total_cmp(&b.1))
        });
        let (g, ratio, value) = worst.unwrap_or((0, 1.0 + e, f64::NAN));
        let grp = &self.groups[g];
        let over = if ratio - 1.0 >= 1e-3 {
            format!("{:.2} % over", (ratio - 1.0) * 100.0)
        } else {
            format!("{:.1e} relative over", ratio - 1.0)
        };
        Error::Infeasible(format!(
            "{} is not met by any order-{} Q with n_i = {} found (from the {} prototype at \
             {:.4} rad/s): the closest reaches {value:.9} against {} ({over}); relax it or \
             the other requirements",
            grp.kind.describe(grp.omega, grp.bound),
            self.st.n,
            self.st.n_i,
            initial.prototype,
            initial.cutoff,
            grp.bound,
        ))
    }

    /// Every requirement checked exactly on `q`.
    fn checks(&self, q: &QFilter) -> Result<Vec<Check>> {
        let mut checks = Vec::with_capacity(self.groups.len());
        for grp in &self.groups {
            let (value, omega) = match grp.kind {
                Kind::SlowestPole => {
                    let m = q
                        .poles()
                        .iter()
                        .map(|p| p.norm())
                        .fold(f64::INFINITY, f64::min);
                    let holds = m >= grp.bound;
                    checks.push(Check {
                        kind: grp.kind,
                        omega: m,
                        bound: grp.bound,
                        value: m,
                        holds,
                        active: m <= grp.bound * (1.0 + 1e-4),
                    });
                    continue;
                }
                Kind::Rejection => (point_value(q, Measure::OneMinusQ, grp.omega)?, grp.omega),
                Kind::RollOff => (point_value(q, Measure::Q, grp.omega)?, grp.omega),
                Kind::QPeak | Kind::OneMinusPeak | Kind::Weight | Kind::Noise => {
                    let m = match grp.kind {
                        Kind::QPeak => Measure::Q,
                        Kind::OneMinusPeak => Measure::OneMinusQ,
                        Kind::Weight => Measure::WeightedQ,
                        _ => Measure::Noise,
                    };
                    let p = measure_peak(q, m, self.weight, grp.omega)?;
                    (p.gain, p.omega)
                }
            };
            let holds = if grp.kind == Kind::Weight {
                value < 1.0
            } else {
                value <= grp.bound
            };
            checks.push(Check {
                kind: grp.kind,
                omega,
                bound: grp.bound,
                value,
                holds,
                active: value >= grp.bound * (1.0 - 1e-4),
            });
        }
        Ok(checks)
    }

    /// The exact checks of the result, and of the start for comparison.
    fn report(
        &self,
        x: &[f64],
        start: &[f64],
        initial: Start,
        converged: bool,
    ) -> Result<(QFilter, Report)> {
        let q = self.st.filter(x)?;
        let q0 = self.st.filter(start)?;
        let (grid_objective, _, _) = evaluate(&self.grid, &self.rows, x);
        let checks = self.checks(&q)?;
        // a certificate of the result as an optimum: every requirement exactly, at a
        // stationary point (an iteration cut off by max_iter has not shown it is one)
        let certified = converged && checks.iter().all(|c| c.holds);
        let report = Report {
            objective: exact_objective(&q, self.objective)?,
            grid_objective,
            initial_objective: exact_objective(&q0, self.objective)?,
            initial_feasible: self.checks(&q0)?.iter().all(|c| c.holds),
            initial,
            q_peak: peak_gain(q.tf())?,
            one_minus_peak: peak_gain(&q.one_minus()?)?,
            checks,
            iterations: self.iterations,
            refinements: self.refinements,
            grid_points: self.grid.omega.len(),
            converged,
            certified,
        };
        Ok((q, report))
    }
}

/// Why an iteration stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Stop {
    /// No step improves the measure (or phase I reached the requirements).
    Stalled,
    /// `max_iter` steps were taken.
    Budget,
    /// The solver returned no solution even with every row.
    Solver,
    /// A grid refinement left a bound violated: phase I is needed again.
    Resume,
}

/// The group index of objective rows.
const OBJECTIVE: usize = usize::MAX;

/// The prototype the iteration started from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Start {
    /// `"binomial"`, `"butterworth"` or `"spread real-pole"` (poles a decade apart).
    pub prototype: &'static str,
    /// Its cutoff, rad/s.
    pub cutoff: f64,
}

fn prototype_spec(spec: &OptimalSpec, cutoff: f64, prototype: Prototype) -> QSpec {
    QSpec {
        cutoff: Some(cutoff),
        integrators: spec.integrators,
        relative_degree: spec.relative_degree,
        prototype,
        unstable_zeros: spec.unstable_zeros.clone(),
        delay: spec.delay,
    }
}

/// Checks the spec's numbers; returns every requirement frequency (the problem's scale).
fn validate(plant: &TransferFunction, spec: &OptimalSpec) -> Result<Vec<f64>> {
    let req = &spec.requirements;
    let nyquist = plant
        .dt()
        .map_or(f64::INFINITY, |dt| std::f64::consts::PI / dt);
    check_pairs("rejection", &req.rejection, nyquist)?;
    check_pairs("roll_off", &req.roll_off, nyquist)?;
    check_pairs("noise", &req.noise, nyquist)?;
    let mut freqs = Vec::new();
    if let Objective::MaxRejection(at) = &spec.objective {
        if at.is_empty() {
            return Err(Error::InvalidValue(
                "max_rejection needs at least one frequency in `at`".into(),
            ));
        }
        let pairs: Vec<(f64, f64)> = at.iter().map(|&w| (w, 1.0)).collect();
        check_pairs("at", &pairs, nyquist)?;
        freqs.extend(at);
        // Without a bound on |Q| everywhere a resonance (or a higher bandwidth) lowers
        // |1 - Q(j w)| at no cost to the objective: there is no optimum.
        if req.q_peak.is_none() && req.one_minus_peak.is_none() && req.weight.is_none() {
            return Err(Error::InvalidValue(
                "max_rejection has no optimum without a bound on |Q| at every frequency: a \
                 resonance or a higher bandwidth lowers |1 - Q(j w)| for free. Give q_peak=, \
                 one_minus_peak= or weight="
                    .into(),
            ));
        }
    }
    for (what, v) in [
        ("q_peak", req.q_peak),
        ("one_minus_peak", req.one_minus_peak),
    ] {
        if let Some(g) = v {
            if !(g.is_finite() && g > 0.0) {
                return Err(Error::InvalidValue(format!(
                    "{what} must be finite and > 0, got {g}"
                )));
            }
        }
    }
    if !(16..=4000).contains(&spec.grid) {
        return Err(Error::InvalidValue(format!(
            "grid must be between 16 and 4000 points, got {}",
            spec.grid
        )));
    }
    if let Some(w) = &req.weight {
        if w.dt() != plant.dt() {
            return Err(Error::Timebase(format!(
                "the weight W must be in the plant's timebase ({}), got {}",
                timebase(plant.dt()),
                timebase(w.dt())
            )));
        }
        if !w.is_proper() || !w.is_stable()? {
            return Err(Error::InvalidValue(
                "the weight W must be a proper, stable transfer function".into(),
            ));
        }
    }
    freqs.extend(req.rejection.iter().map(|p| p.0));
    freqs.extend(req.roll_off.iter().map(|p| p.0));
    freqs.extend(req.noise.iter().map(|p| p.0));
    if let Some(w) = &req.weight {
        freqs.extend(weight_frequencies(w)?.into_iter().filter(|&f| f < nyquist));
    }
    if let Some(r) = req.slowest_pole {
        if !(r.is_finite() && r > 0.0) {
            return Err(Error::InvalidValue(format!(
                "slowest_pole must be finite and > 0 rad/s, got {r}"
            )));
        }
        freqs.push(r.min(nyquist / 2.0));
    }
    if freqs.is_empty() {
        // Every peak is invariant under s -> a s, and without a bound above the bandwidth
        // max(||Q||, ||1 - Q||) falls towards 1 as a pole of Q goes to infinity (Q tends to a
        // first-order filter; closed form for n_i = 1): no optimum exists, at any bandwidth.
        return Err(Error::InvalidValue(
            "the problem has no frequency scale and no optimum: the peaks are unchanged by \
             s -> a s, and they fall towards 1 as a pole of Q goes to infinity (at any fixed \
             bandwidth). Give rejection= bounds (low frequencies) and roll_off= or noise= \
             bounds (high frequencies), or a weight that is not a constant"
                .into(),
        ));
    }
    Ok(freqs)
}

/// The frequencies of a weight's poles and zeros (rad/s; `|ln z| / dt` in discrete time):
/// where `|W|` changes, so where the grid must see `W Q`.
fn weight_frequencies(w: &TransferFunction) -> Result<Vec<f64>> {
    let mut roots = w.poles()?;
    roots.extend(w.zeros()?);
    Ok(roots
        .iter()
        .map(|&r| match w.dt() {
            None => r.norm(),
            Some(dt) => r.ln().norm() / dt,
        })
        .filter(|m| *m > 0.0 && m.is_finite())
        .collect())
}

/// Requirements that no Q of the structure can meet, by closed forms: `Q(0) = 1` (DC, both
/// timebases) and `Q(j inf) = 0` (continuous, `rho_q >= 1`).
fn infeasible_by_closed_form(req: &Requirements, discrete: bool, rho_q: usize) -> Result<()> {
    let fail = |what: String| Err(Error::Infeasible(what));
    if let Some(g) = req.q_peak {
        if g < 1.0 {
            return fail(format!(
                "q_peak ||Q|| <= {g} cannot hold: Q(0) = 1 for every Q with n_i >= 1 (eq. 19), \
                 so ||Q|| >= 1 (missed by {:.3e})",
                1.0 - g
            ));
        }
    }
    if let Some(g) = req.one_minus_peak {
        if rho_q >= 1 && g < 1.0 {
            // continuous: Q(j inf) = 0; discrete: Q(z = inf) = 0 and 1 - Q is analytic outside
            // the unit disc, so the mean of ln|1 - Q| on the circle is >= ln 1 (Jensen)
            let why = if discrete {
                "1 - Q = 1 at z = inf and the mean of ln|1 - Q| on the unit circle is >= 0 (Jensen)"
            } else {
                "Q(j inf) = 0"
            };
            return fail(format!(
                "one_minus_peak ||1 - Q|| <= {g} cannot hold for rho_q >= 1: {why}, so \
                 ||1 - Q|| >= 1 (missed by {:.3e})",
                1.0 - g
            ));
        }
    }
    if let Some(w) = &req.weight {
        let w0 = w.dcgain().abs();
        if w0 >= 1.0 {
            return fail(format!(
                "weight ||W Q|| < 1 cannot hold: Q(0) = 1, so |W(0) Q(0)| = |W(0)| = {w0} >= 1"
            ));
        }
    }
    Ok(())
}

/// The objective evaluated exactly on a filter.
fn exact_objective(q: &QFilter, objective: &Objective) -> Result<f64> {
    match objective {
        Objective::MinPeaks => Ok(peak_gain(q.tf())?
            .gain
            .max(peak_gain(&q.one_minus()?)?.gain)),
        Objective::MaxRejection(at) => at.iter().try_fold(0.0f64, |acc, &w| {
            Ok(acc.max(point_value(q, Measure::OneMinusQ, w)?))
        }),
    }
}

fn point_value(q: &QFilter, m: Measure, omega: f64) -> Result<f64> {
    let g = match m {
        Measure::Q => q.tf().clone(),
        _ => q.one_minus()?,
    };
    Ok(g.frequency_response(&[omega])?[0].norm())
}

/// The exact supremum of a measure over `w >= from`.
fn measure_peak(
    q: &QFilter,
    m: Measure,
    weight: Option<&TransferFunction>,
    from: f64,
) -> Result<Peak> {
    let g = match m {
        Measure::Q => q.tf().clone(),
        Measure::OneMinusQ => q.one_minus()?,
        Measure::WeightedQ => {
            let w = weight.expect("a weight row has a weight");
            let w = if q.dt().is_some() {
                w.to_delta()?
            } else {
                w.clone()
            };
            w.try_mul(q.tf())?
        }
        Measure::Noise => q.design_block()?,
    };
    peak_gain_from(&g, from)
}

#[cfg(test)]
mod tests;
