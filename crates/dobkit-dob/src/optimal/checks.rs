//! The exact side of the design: every requirement checked on the result with the exact
//! peak gains (the grid is only the means), the report, and the requirements no Q of the
//! structure can meet.

use crate::error::{Error, Result};
use crate::norm::{peak_gain, peak_gain_from, Peak};
use crate::qfilter::QFilter;
use crate::tf::TransferFunction;

use super::grid::{evaluate, Measure};
use super::spec::{Objective, Requirements};
use super::Problem;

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

/// What [`optimal_q`](super::optimal_q) did and what the result is, exactly.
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

/// The prototype the iteration started from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Start {
    /// `"binomial"`, `"butterworth"` or `"spread real-pole"` (poles a decade apart).
    pub prototype: &'static str,
    /// Its cutoff, rad/s.
    pub cutoff: f64,
}

/// Requirements that no Q of the structure can meet, by closed forms: `Q(0) = 1` (DC, both
/// timebases) and `Q(j inf) = 0` (continuous, `rho_q >= 1`).
pub(super) fn infeasible_by_closed_form(
    req: &Requirements,
    discrete: bool,
    rho_q: usize,
) -> Result<()> {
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
pub(super) fn exact_objective(q: &QFilter, objective: &Objective) -> Result<f64> {
    match objective {
        Objective::MinPeaks => Ok(peak_gain(q.tf())?
            .gain
            .max(peak_gain(&q.one_minus()?)?.gain)),
        Objective::MaxRejection(at) => at.iter().try_fold(0.0f64, |acc, &w| {
            Ok(acc.max(point_value(q, Measure::OneMinusQ, w)?))
        }),
    }
}

pub(super) fn point_value(q: &QFilter, m: Measure, omega: f64) -> Result<f64> {
    let g = match m {
        Measure::Q => q.tf().clone(),
        _ => q.one_minus()?,
    };
    Ok(g.frequency_response(&[omega])?[0].norm())
}

/// The exact supremum of a measure over `w >= from`.
pub(super) fn measure_peak(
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

impl Problem<'_> {
    /// The `Infeasible` error after phase I stalled: the requirement missed by most.
    pub(super) fn infeasible(&self, x: &[f64], e: f64, initial: Start) -> Error {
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
    pub(super) fn checks(&self, q: &QFilter) -> Result<Vec<Check>> {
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
    pub(super) fn report(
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
