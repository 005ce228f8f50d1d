//! The DOB loop of Fig. 2 in the time domain: realisation, the loop equations in one place
//! ([`LoopSystem::eval`]), and the three ways of stepping it.
//!
//! Signals (docs/design.md): `y_m = y + xi`, `e = r - y_m`, `u_a = C e` (`u_a = r` without a
//! controller: Fig. 1), `d_hat = Q P_n^-1 y_m - Q u_o`, `u = u_a - d_hat`, and the plant input
//! `u_p = u_o + d + f(y, v)` with `u_o = sat(u)` the applied command and `f` the plant-side
//! forces (cogging minus friction). The DOB is fed the applied command `u_o`, as a drive that
//! knows its current limit does: fed the unsaturated `u` it would read the saturation deficit
//! as a disturbance and wind up.
//!
//! - `exact`: an LTI loop is one state space (built by evaluating the loop equations on unit
//!   vectors, so there is no second copy of them) stepped by its exact zero- or first-order-hold
//!   discretisation: no truncation error at all.
//! - `rk4`: fixed-step classical Runge-Kutta with optional substeps, for loops with friction,
//!   cogging or saturation. The step is refused when `h max|lambda|` of the linearised loop
//!   exceeds [`RK4_BOUND`].
//! - sampled data (`Ts`): controller and DOB discretised (zoh or tustin) and updated every `Ts`,
//!   their outputs held; the plant stays continuous (stepped exactly, or by RK4 with forces).
//!   Blocks given in discrete time (a discrete QFilter, a discrete controller) are used as
//!   they are, stepped in the delta operator (`x += Ts (A_delta x + B_delta w)`), and make the
//!   loop sampled at their `dt`. A delay at the plant input is a delay line on the grid.

// Index loops over small dense row-major matrices say what they compute more plainly than zips.
#![allow(clippy::needless_range_loop)]

use nalgebra::DMatrix;

use super::grid::Grid;
use super::signal::Nonlinear;
use crate::def::Dob;
use crate::discrete::Method;
use crate::error::{Error, Result};
use crate::exec::Stop;
use crate::ode::Integrator;
use crate::ss::{eigenvalues, row_observer_ss, tf_to_ss, Form, StateSpace};
use crate::tf::TransferFunction;

/// The recorded signals, in this order.
pub const OUTPUTS: [&str; 7] = ["y", "y_m", "e", "u_a", "d_hat", "u", "u_p"];

/// Largest accepted `h max|lambda|` for RK4. Its stability region reaches 2.785 on the negative
/// real axis and 2.828 on the imaginary axis; the margin is for the transient growth of the
/// repeated poles DOB filters have by design (docs/numerics.md).
pub const RK4_BOUND: f64 = 2.5;

/// How inputs behave between grid points.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Hold {
    /// Piecewise constant (a sampled signal through a DAC).
    Zoh,
    /// Piecewise linear (python-control's `forced_response` interpretation).
    Foh,
}

/// One simulation's inputs.
#[derive(Clone, Debug, PartialEq)]
pub struct SimSpec {
    /// The uniform time grid.
    pub grid: Grid,
    /// Reference (or `u_a` without a controller), on `t`; empty means zero.
    pub r: Vec<f64>,
    /// Input disturbance, on `t`; empty means zero.
    pub d: Vec<f64>,
    /// Measurement noise, on `t`; empty means zero.
    pub xi: Vec<f64>,
    /// Friction, cogging, saturation.
    pub nonlinear: Nonlinear,
    /// `None`: exact for LTI loops, RK4 otherwise.
    pub integrator: Option<Integrator>,
    /// Input interpolation between grid points.
    pub hold: Hold,
    /// Sampled-data controller and DOB: `(Ts, discretisation)`.
    pub sampling: Option<(f64, Method)>,
    /// Computation / transport delay at the plant input, seconds (sampled loops): the plant
    /// receives the command the loop applied `delay` earlier (zero before that).
    pub delay: f64,
    /// Initial plant output and derivatives `(y, y', ...)`; the controller starts at zero
    /// state, the DOB at rest for the initial position.
    pub y0: Vec<f64>,
    /// Which of [`OUTPUTS`] to keep (the others come back empty): batch runs keep memory low.
    pub record: [bool; 7],
}

impl SimSpec {
    /// A spec on `grid` with zero inputs, default options.
    pub fn new(grid: Grid) -> Self {
        Self {
            grid,
            r: Vec::new(),
            d: Vec::new(),
            xi: Vec::new(),
            nonlinear: Nonlinear::default(),
            integrator: None,
            hold: Hold::Zoh,
            sampling: None,
            delay: 0.0,
            y0: Vec::new(),
            record: [true; 7],
        }
    }
}

/// The recorded signals on the grid of the [`SimSpec`], in the order of [`OUTPUTS`].
#[derive(Clone, Debug, PartialEq)]
pub struct SimOutput {
    /// `y, y_m, e, u_a, d_hat, u, u_p`, each of `len(t)` (empty when not recorded).
    pub signals: [Vec<f64>; 7],
}

/// A realised block, dense row-major for allocation-free stepping.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Block {
    pub(super) n: usize,
    pub(super) m: usize,
    pub(super) a: Vec<f64>,
    pub(super) b: Vec<f64>,
    /// First output row only.
    pub(super) c: Vec<f64>,
    /// First output row only.
    pub(super) d: Vec<f64>,
    pub(super) ss: StateSpace,
    /// `Some(Ts)`: a discrete block in delta form, updated `x += Ts (A x + B w)`; `None`:
    /// continuous (`x' = A x + B w`) or shift form (`x <- A x + B w`) by context.
    pub(super) h: Option<f64>,
}

pub(super) fn row_major(m: &DMatrix<f64>) -> Vec<f64> {
    (0..m.nrows())
        .flat_map(|i| (0..m.ncols()).map(move |j| m[(i, j)]))
        .collect()
}

impl Block {
    /// From the first output of `ss`, in power-of-two balanced coordinates (exact similarity).
    pub(super) fn new(ss: &StateSpace) -> Result<Self> {
        let (a, b, c) = ss.balanced_matrices();
        let d = ss.d().rows(0, 1).into_owned();
        let ss = StateSpace::new(a, b, c.rows(0, 1).into_owned(), d, ss.dt())?;
        Ok(Self::raw(ss))
    }

    pub(super) fn raw(ss: StateSpace) -> Self {
        Self {
            n: ss.n_states(),
            m: ss.b().ncols(),
            a: row_major(ss.a()),
            b: row_major(ss.b()),
            c: row_major(ss.c()),
            d: row_major(ss.d()),
            ss,
            h: None,
        }
    }

    /// A discrete block from its delta-form realisation (`ss` holds `A_delta, B_delta`).
    fn delta(ss: &StateSpace, h: f64) -> Result<Self> {
        let mut b = Self::new(ss)?;
        b.h = Some(h);
        Ok(b)
    }

    /// One sample of a discrete block: `x += h (A x + B w)` in delta form, `x <- A x + B w`
    /// in shift form. `tmp` holds at least `n` values.
    #[inline]
    pub(super) fn update(&self, x: &mut [f64], w: &[f64], tmp: &mut [f64]) {
        let tmp = &mut tmp[..self.n];
        self.deriv(x, w, tmp);
        match self.h {
            Some(h) => x
                .iter_mut()
                .zip(tmp.iter())
                .for_each(|(xi, d)| *xi += h * d),
            None => x.copy_from_slice(tmp),
        }
    }

    /// `out = A x + B w`.
    #[inline]
    pub(super) fn deriv(&self, x: &[f64], w: &[f64], out: &mut [f64]) {
        for i in 0..self.n {
            let mut acc = dot(&self.a[i * self.n..(i + 1) * self.n], x);
            for (j, wj) in w.iter().enumerate() {
                acc += self.b[i * self.m + j] * wj;
            }
            out[i] = acc;
        }
    }
}

#[inline]
pub(super) fn dot(a: &[f64], x: &[f64]) -> f64 {
    a.iter().zip(x).map(|(p, q)| p * q).sum()
}

/// `u` with `u + dou sat(u) = rhs` (unique for `1 + dou > 0`: the left side is increasing).
#[inline]
pub(super) fn solve_command(rhs: f64, dou: f64, limit: Option<f64>) -> f64 {
    match limit {
        Some(l) if rhs.abs() > (1.0 + dou) * l => rhs - dou * l * rhs.signum(),
        _ => rhs / (1.0 + dou),
    }
}

#[inline]
pub(super) fn saturate(u: f64, limit: Option<f64>) -> f64 {
    limit.map_or(u, |l| u.clamp(-l, l))
}

/// The loop of Fig. 2, realised.
#[derive(Clone, Debug, PartialEq)]
pub struct LoopSystem {
    pub(super) plant: Block,
    pub(super) controller: Option<Block>,
    /// Inputs `(u_o, y_m)`, output `d_hat`.
    pub(super) observer: Option<Block>,
    /// `C_p A_p`: the plant velocity `y'` when `C_p B_p = 0` and `D_p = 0`.
    pub(super) v_row: Option<Vec<f64>>,
    /// `1 - Q(inf) + P(inf) (C(inf) + (Q P_n^-1)(inf))`: the algebraic loop's determinant (the
    /// observer's `u` feedthrough is `-Q(inf)`).
    pub(super) det: f64,
    /// The sampling time of blocks given in discrete time (then the loop is sampled).
    pub(super) dt: Option<f64>,
}

fn continuous_proper(what: &str, g: &TransferFunction) -> Result<StateSpace> {
    if g.is_discrete() {
        return Err(Error::Timebase(format!(
            "{what} must be continuous time; the loop discretises it itself when simulate gets dt="
        )));
    }
    if !g.is_proper() {
        return Err(Error::Improper(format!(
            "{what} is improper (numerator degree {} > denominator degree {}): give a derivative filter",
            g.num().degree(),
            g.den().degree()
        )));
    }
    tf_to_ss(g, Form::Observer)
}

impl LoopSystem {
    /// Realises the loop for the true plant `plant`, the DOB and the controller.
    ///
    /// The plant is continuous. The DOB and the controller are continuous, or both (those
    /// present) discrete with one `dt`: a discrete QFilter and controller run as designed,
    /// in delta form, and the loop is sampled at their `dt`.
    pub fn new(
        plant: &TransferFunction,
        dob: Dob<'_>,
        controller: Option<&TransferFunction>,
    ) -> Result<Self> {
        let p = Block::new(&continuous_proper("the plant", plant)?)?;
        let dob_dt = match dob {
            Dob::Def(q) => q.dt(),
            Dob::Filter { q, .. } => q.dt(),
            _ => None,
        };
        let ctrl_dt = controller.and_then(|c| c.dt());
        let dt = match (
            dob_dt,
            ctrl_dt,
            controller.is_some(),
            matches!(dob, Dob::None),
        ) {
            (None, None, _, _) => None,
            (Some(a), Some(b), _, _) if a == b => Some(a),
            (Some(a), None, false, _) => Some(a),
            (None, Some(b), _, true) => Some(b),
            (a, b, _, _) => {
                let f =
                    |d: Option<f64>| d.map_or("continuous".to_string(), |t| format!("dt = {t}"));
                return Err(Error::Timebase(format!(
                    "the DOB is {} and the controller {}: give both in discrete time with one dt (c2d(C, Ts)), or both continuous with dt= in simulate",
                    f(a),
                    f(b)
                )));
            }
        };
        let controller = match (controller, dt) {
            (None, _) => None,
            (Some(c), Some(t)) => {
                if !c.is_proper() {
                    return Err(Error::Improper(
                        "the controller is improper: give a derivative filter".into(),
                    ));
                }
                let c = c.to_delta()?;
                Some(Block::delta(
                    &row_observer_ss(std::slice::from_ref(c.num()), c.den())?,
                    t,
                )?)
            }
            (Some(c), None) => Some(Block::new(&continuous_proper("the controller", c)?)?),
        };
        let observer = match dob {
            Dob::None => None,
            Dob::Uido(u) => Some(Block::new(&u.observer_ss()?)?),
            d => {
                // in s, or in delta for a discrete DOB
                let (g, a, b) = d.polys()?;
                let ss = row_observer_ss(&[-&b, a], &g)?;
                Some(match dt {
                    Some(t) => Block::delta(&ss, t)?,
                    None => Block::new(&ss)?,
                })
            }
        };
        if let Some(o) = &observer {
            let unstable = |l: &num_complex::Complex64| match o.h {
                None => l.re >= 0.0,
                Some(h) => 2.0 * l.re + h * l.norm_sqr() >= 0.0,
            };
            let bad = eigenvalues(o.ss.a())?.into_iter().find(unstable);
            if let Some(l) = bad {
                let at =
                    o.h.map_or(format!("{l}"), |h| format!("z = {}", l * h + 1.0));
                return Err(Error::Unstable(format!(
                    "the DOB's own dynamics have a pole at {at} (Q P_n^-1 or Q unstable): design Q with design_q, which cancels right-half-plane zeros of P_n"
                )));
            }
        }
        let dp = p.d[0];
        let kc = controller.as_ref().map_or(0.0, |c| c.d[0]);
        let (dou, doy) = observer.as_ref().map_or((0.0, 0.0), |o| (o.d[0], o.d[1]));
        let det = 1.0 + dou + dp * (kc + doy);
        let scale = 1.0 + dou.abs() + (dp * (kc + doy)).abs();
        if det.abs() <= 1e-12 * scale {
            return Err(Error::Improper(format!(
                "algebraic loop: 1 - Q(inf) + P(inf) (C(inf) + Q P_n^-1(inf)) = {det:e}; the loop is not well posed (make P, C or Q strictly proper)"
            )));
        }
        let cb = dot(&p.c, &(0..p.n).map(|i| p.b[i]).collect::<Vec<_>>());
        let v_row = (dp == 0.0 && cb == 0.0).then(|| {
            (0..p.n)
                .map(|j| (0..p.n).map(|i| p.c[i] * p.a[i * p.n + j]).sum())
                .collect()
        });
        Ok(Self {
            plant: p,
            controller,
            observer,
            v_row,
            det,
            dt,
        })
    }

    pub(super) fn sizes(&self) -> (usize, usize, usize) {
        (
            self.plant.n,
            self.controller.as_ref().map_or(0, |c| c.n),
            self.observer.as_ref().map_or(0, |o| o.n),
        )
    }

    /// Number of states of the whole loop (plant, controller, DOB).
    pub fn n_states(&self) -> usize {
        let (a, b, c) = self.sizes();
        a + b + c
    }

    /// `(u, u_o, u_a, d_hat)` from the measurement: the command part of the loop equations,
    /// shared by the continuous loop and the sampled controller (`ctrl`, `obs` are the blocks in
    /// use with their states `xc`, `xo`, the signals `(y, r, xi)`). Needs a strictly proper
    /// plant (`y` from the state).
    #[inline]
    pub(super) fn command(
        ctrl: Option<(&Block, &[f64])>,
        obs: Option<(&Block, &[f64])>,
        [y, r, xi]: [f64; 3],
        limit: Option<f64>,
    ) -> (f64, f64, f64, f64) {
        let y_m = y + xi;
        let u_a = match ctrl {
            Some((c, xc)) => dot(&c.c, xc) + c.d[0] * (r - y_m),
            None => r,
        };
        let (rhs, dou) = match obs {
            Some((o, xo)) => (u_a - dot(&o.c, xo) - o.d[1] * y_m, o.d[0]),
            None => (u_a, 0.0),
        };
        let u = solve_command(rhs, dou, limit);
        (u, saturate(u, limit), u_a, u_a - u)
    }

    /// The loop equations: `xdot` of the whole loop and the seven signals at state `x` and
    /// inputs `w = (r, d, xi)`. Nonlinear elements require `D_p = 0` (checked by the callers).
    #[inline]
    pub(super) fn eval(
        &self,
        x: &[f64],
        w: [f64; 3],
        nl: &Nonlinear,
        xdot: &mut [f64],
    ) -> [f64; 7] {
        self.eval_delayed(x, w, nl, xdot, None).0
    }

    /// [`Self::eval`] with the plant input cut: with `delayed = Some(v)` the plant receives
    /// `v + d + f` (the command of a delay line) instead of the command `u_o` the loop applies
    /// now, which is returned alongside the signals. Needs `D_p = 0` when `delayed` is given.
    #[inline]
    pub(super) fn eval_delayed(
        &self,
        x: &[f64],
        w: [f64; 3],
        nl: &Nonlinear,
        xdot: &mut [f64],
        delayed: Option<f64>,
    ) -> ([f64; 7], f64) {
        let (np, nc, _) = self.sizes();
        let (xp, rest) = x.split_at(np);
        let (xc, xo) = rest.split_at(nc);
        let [r, d, xi] = w;
        let p = &self.plant;
        let dp = p.d[0];
        let (y, u, u_o, u_a, d_hat, u_p);
        if dp == 0.0 {
            y = dot(&p.c, xp);
            (u, u_o, u_a, d_hat) = Self::command(
                self.controller.as_ref().map(|c| (c, xc)),
                self.observer.as_ref().map(|o| (o, xo)),
                [y, r, xi],
                nl.saturation,
            );
            let v = self.v_row.as_ref().map_or(0.0, |row| dot(row, xp));
            u_p = delayed.unwrap_or(u_o) + d + nl.plant_force(y, v);
        } else {
            // A biproper plant closes an algebraic loop through D_p: solve the 2x2 system for
            // (u, y) exactly (LTI only).
            let (kc, base) = match &self.controller {
                Some(c) => (c.d[0], dot(&c.c, xc) + c.d[0] * (r - xi)),
                None => (0.0, r),
            };
            let (co_x, doy) = self
                .observer
                .as_ref()
                .map_or((0.0, 0.0), |o| (dot(&o.c, xo), o.d[1]));
            let rhs_y = dot(&p.c, xp) + dp * d;
            let rhs_u = base - co_x - doy * xi;
            u = (rhs_u - (kc + doy) * rhs_y) / self.det;
            y = rhs_y + dp * u;
            u_o = u;
            u_a = base - kc * y;
            d_hat = u_a - u;
            u_p = u + d;
        }
        let y_m = y + xi;
        let e = r - y_m;
        let (dxp, rest) = xdot.split_at_mut(np);
        let (dxc, dxo) = rest.split_at_mut(nc);
        p.deriv(xp, &[u_p], dxp);
        if let Some(c) = &self.controller {
            c.deriv(xc, &[e], dxc);
        }
        if let Some(o) = &self.observer {
            o.deriv(xo, &[u_o, y_m], dxo);
        }
        ([y, y_m, e, u_a, d_hat, u, u_p], u_o)
    }

    /// The LTI loop with its plant input cut for a delay line: inputs `(r, d, xi, v)` with `v`
    /// the delayed command, outputs [`OUTPUTS`] and the applied command `u_o` (8 rows).
    pub(super) fn cut_loop(&self) -> Result<StateSpace> {
        self.linearise(true)
    }

    /// The LTI loop as one state space: inputs `(r, d, xi)`, outputs [`OUTPUTS`]. Built by
    /// evaluating the loop equations on unit vectors (they are linear without nonlinear elements).
    pub fn closed_loop(&self) -> Result<StateSpace> {
        if let Some(t) = self.dt {
            return Err(Error::Timebase(format!(
                "this loop has discrete blocks (dt = {t}): it is a sampled-data loop, with no single continuous state space; simulate it, or analyse it with dob_loop on the plant's ZOH image"
            )));
        }
        self.linearise(false)
    }

    /// The loop equations evaluated on unit vectors: the state space of [`Self::closed_loop`],
    /// or with `cut` that of [`Self::cut_loop`] (a fourth input, the delayed command, and an
    /// eighth output, the applied command).
    fn linearise(&self, cut: bool) -> Result<StateSpace> {
        let n = self.n_states();
        let (m, rows) = if cut { (4, 8) } else { (3, 7) };
        let lin = Nonlinear::default();
        let mut a = DMatrix::zeros(n, n);
        let mut b = DMatrix::zeros(n, m);
        let mut c = DMatrix::zeros(rows, n);
        let mut d = DMatrix::zeros(rows, m);
        let mut x = vec![0.0; n];
        let mut xdot = vec![0.0; n];
        let column = |x: &[f64], input: Option<usize>, xdot: &mut [f64]| {
            let mut w = [0.0; 3];
            let mut v = 0.0;
            match input {
                Some(3) => v = 1.0,
                Some(j) => w[j] = 1.0,
                None => {}
            }
            let (z, u) = self.eval_delayed(x, w, &lin, xdot, cut.then_some(v));
            let mut out = z.to_vec();
            if cut {
                out.push(u);
            }
            nalgebra::DVector::from_vec(out)
        };
        for j in 0..n {
            x[j] = 1.0;
            let z = column(&x, None, &mut xdot);
            x[j] = 0.0;
            a.set_column(j, &nalgebra::DVector::from_column_slice(&xdot));
            c.set_column(j, &z);
        }
        for j in 0..m {
            let z = column(&x, Some(j), &mut xdot);
            b.set_column(j, &nalgebra::DVector::from_column_slice(&xdot));
            d.set_column(j, &z);
        }
        StateSpace::new(a, b, c, d, None)
    }

    /// The plant state with output derivatives `y0 = (y, y', ...)` (padded with zeros) at rest
    /// input: `O x = y0` with the observability matrix `O`.
    pub(super) fn plant_state(&self, y0: &[f64]) -> Result<Vec<f64>> {
        let np = self.plant.n;
        if y0.len() > np {
            return Err(Error::Dimension(format!(
                "x0 gives {} initial output derivatives, the plant has {np} states",
                y0.len()
            )));
        }
        if y0.iter().all(|v| *v == 0.0) {
            return Ok(vec![0.0; np]);
        }
        let o = self.plant.ss.obsv();
        let mut rhs = nalgebra::DVector::zeros(np);
        for (i, v) in y0.iter().enumerate() {
            rhs[i] = *v;
        }
        let x = o.lu().solve(&rhs).ok_or_else(|| {
            Error::Observability("x0: the plant realisation is not observable".into())
        })?;
        Ok(x.iter().copied().collect())
    }

    /// Linearised `h max|lambda|` check for RK4 on the matrix `a` (plant rows `0..np` get the
    /// force slopes): returns the worst `max|lambda|`.
    pub(super) fn max_rate(&self, a: &DMatrix<f64>, nl: &Nonlinear) -> Result<f64> {
        let p = &self.plant;
        let f_slope = nl.friction.as_ref().map_or(0.0, |f| f.max_slope());
        let k_cog: f64 = nl.cogging.iter().map(|c| c.max_stiffness()).sum();
        let mut worst = 0.0f64;
        for sign in if k_cog > 0.0 {
            vec![1.0, -1.0]
        } else {
            vec![0.0]
        } {
            let mut m = a.clone();
            for i in 0..p.n {
                for j in 0..p.n {
                    let v = self.v_row.as_ref().map_or(0.0, |r| r[j]);
                    m[(i, j)] += p.b[i] * (-f_slope * v + sign * k_cog * p.c[j]);
                }
            }
            let rate = eigenvalues(&m)?
                .iter()
                .map(|l| l.norm())
                .fold(0.0, f64::max);
            worst = worst.max(rate);
        }
        Ok(worst)
    }

    pub(super) fn check_rk4(
        &self,
        a: &DMatrix<f64>,
        nl: &Nonlinear,
        h: f64,
        substeps: usize,
    ) -> Result<()> {
        let rate = self.max_rate(a, nl)?;
        let hs = h / substeps as f64;
        if hs * rate > RK4_BOUND {
            let need = (h * rate / RK4_BOUND).ceil();
            return Err(Error::Numerical(format!(
                "rk4: h max|lambda| = {:.4} exceeds the stability bound {RK4_BOUND} (step {hs:e} s, fastest linearised mode {rate:e} rad/s); use substeps >= {need} or a finer t{}",
                hs * rate,
                if nl.is_linear() { ", or method='exact'" } else { "" }
            )));
        }
        Ok(())
    }

    /// Simulates the loop on `spec.grid`.
    pub fn simulate(&self, spec: &SimSpec) -> Result<SimOutput> {
        self.simulate_until(spec, &Stop::default())
    }

    /// [`LoopSystem::simulate`], ended early with `Interrupted` when `stop` is set.
    pub fn simulate_until(&self, spec: &SimSpec, stop: &Stop) -> Result<SimOutput> {
        spec.grid.validate()?;
        let h = spec.grid.h;
        for (name, v) in [("r", &spec.r), ("d", &spec.d), ("xi", &spec.xi)] {
            if !v.is_empty() && v.len() != spec.grid.len {
                return Err(Error::Dimension(format!(
                    "{name} has {} samples for {} time points",
                    v.len(),
                    spec.grid.len
                )));
            }
            crate::error::check_finite(name, v)?;
        }
        spec.nonlinear.validate()?;
        let nl = &spec.nonlinear;
        if !nl.is_linear() && self.plant.d[0] != 0.0 {
            return Err(Error::Improper(
                "friction, cogging and saturation need a strictly proper plant (a biproper plant closes a nonlinear algebraic loop)".into(),
            ));
        }
        if let (Some(_), Some(o)) = (nl.saturation, &self.observer) {
            if 1.0 + o.d[0] <= 0.0 {
                return Err(Error::Improper(format!(
                    "saturation with Q(inf) = {} >= 1: u - Q(inf) sat(u) = rhs has no unique solution; use a strictly proper Q",
                    -o.d[0]
                )));
            }
        }
        if nl.needs_velocity() && self.v_row.is_none() {
            return Err(Error::InvalidValue(
                "friction needs the plant velocity as a state: the plant's relative degree must be >= 2".into(),
            ));
        }
        let integrator = spec.integrator.unwrap_or(if nl.is_linear() {
            Integrator::Exact
        } else {
            Integrator::Rk4 { substeps: 1 }
        });
        integrator.validate()?;
        if integrator == Integrator::SemiImplicitEuler {
            return Err(Error::InvalidValue(
                "semi-implicit Euler is for mechanical (q, qd) states; the DOB loop takes method='exact' or 'rk4'".into(),
            ));
        }
        let forces = nl.friction.is_some() || !nl.cogging.is_empty();
        let sampled_exact_ok = (spec.sampling.is_some() || self.dt.is_some()) && !forces;
        if integrator == Integrator::Exact && !nl.is_linear() && !sampled_exact_ok {
            return Err(Error::InvalidValue(
                "method='exact' needs an LTI loop (or, with dt, an LTI plant); friction, cogging or continuous-time saturation need method='rk4'"
                    .into(),
            ));
        }
        let sampling = match (self.dt, spec.sampling) {
            (None, s) => s,
            (Some(t), None) => Some((t, Method::Zoh)), // the method is unused: nothing to discretise
            (Some(t), Some((ts, m))) if ts == t => Some((ts, m)),
            (Some(t), Some((ts, _))) => {
                return Err(Error::Timebase(format!(
                    "simulate's dt = {ts} differs from the dt = {t} of the loop's discrete blocks"
                )))
            }
        };
        if !(spec.delay.is_finite() && spec.delay >= 0.0) {
            return Err(Error::InvalidValue(format!(
                "delay must be finite and >= 0 seconds, got {}",
                spec.delay
            )));
        }
        if spec.delay > 0.0 && self.plant.d[0] != 0.0 {
            return Err(Error::Improper(
                "a delay at the plant input needs a strictly proper plant".into(),
            ));
        }
        let xp0 = self.plant_state(&spec.y0)?;
        match sampling {
            None => self.run_continuous(spec, h, integrator, xp0, stop),
            Some(sampling) => self.run_sampled(spec, h, sampling, integrator, xp0, stop),
        }
    }
}

/// The DOB's state at rest for a measurement held at `y` and no command (`u_o = 0`): what it
/// has converged to when the plant started at `y`, so that an initial position is not a step
/// into `Q P_n^-1`. `x = -A^-1 B_y y` (continuous) or `(I - Phi)^-1 Gamma_y y` (discrete); zero
/// when the observer has an integrator (no rest state) or `y = 0`.
pub(super) fn rest_state(ss: &StateSpace, y: f64, discrete: bool) -> Vec<f64> {
    let n = ss.n_states();
    if y == 0.0 || n == 0 {
        return vec![0.0; n];
    }
    let m = if discrete {
        DMatrix::identity(n, n) - ss.a()
    } else {
        -ss.a()
    };
    let rhs = ss.b().column(1) * y;
    m.lu()
        .solve(&rhs)
        .filter(|x| x.iter().all(|v| v.is_finite()))
        .map_or_else(|| vec![0.0; n], |x| x.iter().copied().collect())
}

/// The delay of `spec` in grid steps of `h`, at most the run's length (a longer delay means
/// the plant never sees a command in the run): a refusal naming a step that would do when it
/// is not a whole number of them.
pub(super) fn delay_steps(spec: &SimSpec, h: f64) -> Result<usize> {
    let ratio = spec.delay / h;
    let steps = ratio.round();
    if (ratio - steps).abs() > 1e-9 * steps.max(1.0) {
        let n = ratio.ceil().max(1.0);
        return Err(Error::InvalidValue(format!(
            "delay = {:e} s is not a multiple of the time step h = {h:e} s (ratio {ratio}); a step of {:e} s would do (delay / {n})",
            spec.delay,
            spec.delay / n
        )));
    }
    Ok((steps.min(spec.grid.len as f64)) as usize)
}

/// `v[k]`, with an empty signal meaning zero.
#[inline]
pub(super) fn at(v: &[f64], k: usize) -> f64 {
    v.get(k).copied().unwrap_or(0.0)
}

#[inline]
pub(super) fn record(out: &mut [Vec<f64>; 7], z: [f64; 7], keep: &[bool; 7]) {
    for ((o, v), k) in out.iter_mut().zip(z).zip(keep) {
        if *k {
            o.push(v);
        }
    }
}

pub(super) fn check_state(x: &[f64], k: usize, t: f64) -> Result<()> {
    if x.iter().all(|v| v.is_finite() && v.abs() < 1e150) {
        Ok(())
    } else {
        Err(Error::Numerical(format!(
            "the simulation diverged at step {k} (t = {t}): a state is no longer finite; the loop is unstable or the step too large"
        )))
    }
}
