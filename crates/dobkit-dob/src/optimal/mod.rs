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

mod checks;
mod grid;
mod runaway;
mod socp;
mod spec;

use num_complex::Complex64;

use crate::error::{Error, Result};
use crate::poly::Poly;
use crate::qfilter::{design_q, Prototype, QFilter, QSpec};
use crate::tf::TransferFunction;
use socp::{Affine, Linear, Phase, Row};

use checks::{infeasible_by_closed_form, measure_peak};
pub use checks::{Check, Kind, Report, Start};
use grid::{active_rows, evaluate, Grid, Group, Measure, Structure};
use spec::{prototype_spec, validate};
pub use spec::{Objective, OptimalSpec, Requirements};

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

#[cfg(test)]
mod tests;
