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

// Index loops over small dense row-major matrices say what they compute more plainly than zips.
#![allow(clippy::needless_range_loop)]

use nalgebra::DMatrix;

use super::signal::Nonlinear;
use crate::def::Dob;
use crate::discrete::{c2d, hold_matrices, Method};
use crate::error::{Error, Result};
use crate::ss::{eigenvalues, row_observer_ss, tf_to_ss, Form, StateSpace};
use crate::tf::TransferFunction;
use crate::uido::Uido;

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

/// The integration method.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Integrator {
    /// Exact discretisation of the LTI loop (or plant).
    Exact,
    /// Classical RK4 with `substeps` per grid step.
    Rk4 { substeps: usize },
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
struct Block {
    n: usize,
    m: usize,
    a: Vec<f64>,
    b: Vec<f64>,
    /// First output row only.
    c: Vec<f64>,
    /// First output row only.
    d: Vec<f64>,
    ss: StateSpace,
}

fn row_major(m: &DMatrix<f64>) -> Vec<f64> {
    (0..m.nrows())
        .flat_map(|i| (0..m.ncols()).map(move |j| m[(i, j)]))
        .collect()
}

impl Block {
    /// From the first output of `ss`, in power-of-two balanced coordinates (exact similarity).
    fn new(ss: &StateSpace) -> Result<Self> {
        let (a, b, c) = ss.balanced_matrices();
        let d = ss.d().rows(0, 1).into_owned();
        let ss = StateSpace::new(a, b, c.rows(0, 1).into_owned(), d, ss.dt())?;
        Ok(Self::raw(ss))
    }

    fn raw(ss: StateSpace) -> Self {
        Self {
            n: ss.n_states(),
            m: ss.b().ncols(),
            a: row_major(ss.a()),
            b: row_major(ss.b()),
            c: row_major(ss.c()),
            d: row_major(ss.d()),
            ss,
        }
    }

    /// `out = A x + B w`.
    #[inline]
    fn deriv(&self, x: &[f64], w: &[f64], out: &mut [f64]) {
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
fn dot(a: &[f64], x: &[f64]) -> f64 {
    a.iter().zip(x).map(|(p, q)| p * q).sum()
}

/// `u` with `u + dou sat(u) = rhs` (unique for `1 + dou > 0`: the left side is increasing).
#[inline]
fn solve_command(rhs: f64, dou: f64, limit: Option<f64>) -> f64 {
    match limit {
        Some(l) if rhs.abs() > (1.0 + dou) * l => rhs - dou * l * rhs.signum(),
        _ => rhs / (1.0 + dou),
    }
}

#[inline]
fn saturate(u: f64, limit: Option<f64>) -> f64 {
    limit.map_or(u, |l| u.clamp(-l, l))
}

/// The DOB block of a loop.
#[derive(Clone, Copy, Debug)]
pub enum LoopDob<'a> {
    /// No DOB.
    None,
    /// A DEF: a designed QFilter, or any Q with its nominal plant.
    Def(Dob<'a>),
    /// Johnson's UIDO, run as its observer state space (`observer_ss`).
    Uido(&'a Uido),
}

/// The loop of Fig. 2, realised.
#[derive(Clone, Debug, PartialEq)]
pub struct LoopSystem {
    plant: Block,
    controller: Option<Block>,
    /// Inputs `(u_o, y_m)`, output `d_hat`.
    observer: Option<Block>,
    /// `C_p A_p`: the plant velocity `y'` when `C_p B_p = 0` and `D_p = 0`.
    v_row: Option<Vec<f64>>,
    /// `1 - Q(inf) + P(inf) (C(inf) + (Q P_n^-1)(inf))`: the algebraic loop's determinant (the
    /// observer's `u` feedthrough is `-Q(inf)`).
    det: f64,
}

fn continuous_proper(what: &str, g: &TransferFunction) -> Result<StateSpace> {
    if g.is_discrete() {
        return Err(Error::Timebase(format!(
            "{what} must be continuous time; the loop discretises it itself when Ts is given"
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
    pub fn new(
        plant: &TransferFunction,
        dob: LoopDob<'_>,
        controller: Option<&TransferFunction>,
    ) -> Result<Self> {
        let p = Block::new(&continuous_proper("the plant", plant)?)?;
        let controller = controller
            .map(|c| continuous_proper("the controller", c).and_then(|s| Block::new(&s)))
            .transpose()?;
        let observer = match dob {
            LoopDob::None => None,
            LoopDob::Def(d) => {
                let (g, a, b) = d.polys()?;
                Some(Block::new(&row_observer_ss(&[-&b, a], &g)?)?)
            }
            LoopDob::Uido(u) => Some(Block::new(&u.observer_ss()?)?),
        };
        if let Some(o) = &observer {
            let bad = eigenvalues(o.ss.a())?.into_iter().find(|l| l.re >= 0.0);
            if let Some(l) = bad {
                return Err(Error::Unstable(format!(
                    "the DOB's own dynamics have a pole at {l} (Q P_n^-1 or Q unstable): design Q with design_q, which cancels right-half-plane zeros of P_n"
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
        })
    }

    fn sizes(&self) -> (usize, usize, usize) {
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
    /// use, `xc`, `xo` their states). Needs a strictly proper plant (`y` from the state).
    #[inline]
    #[allow(clippy::too_many_arguments)]
    fn command(
        ctrl: Option<&Block>,
        obs: Option<&Block>,
        y: f64,
        r: f64,
        xi: f64,
        xc: &[f64],
        xo: &[f64],
        limit: Option<f64>,
    ) -> (f64, f64, f64, f64) {
        let y_m = y + xi;
        let u_a = match ctrl {
            Some(c) => dot(&c.c, xc) + c.d[0] * (r - y_m),
            None => r,
        };
        let (rhs, dou) = match obs {
            Some(o) => (u_a - dot(&o.c, xo) - o.d[1] * y_m, o.d[0]),
            None => (u_a, 0.0),
        };
        let u = solve_command(rhs, dou, limit);
        (u, saturate(u, limit), u_a, u_a - u)
    }

    /// The loop equations: `xdot` of the whole loop and the seven signals at state `x` and
    /// inputs `w = (r, d, xi)`. Nonlinear elements require `D_p = 0` (checked by the callers).
    #[inline]
    fn eval(&self, x: &[f64], w: [f64; 3], nl: &Nonlinear, xdot: &mut [f64]) -> [f64; 7] {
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
                self.controller.as_ref(),
                self.observer.as_ref(),
                y,
                r,
                xi,
                xc,
                xo,
                nl.saturation,
            );
            let v = self.v_row.as_ref().map_or(0.0, |row| dot(row, xp));
            u_p = u_o + d + nl.plant_force(y, v);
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
        [y, y_m, e, u_a, d_hat, u, u_p]
    }

    /// The LTI loop as one state space: inputs `(r, d, xi)`, outputs [`OUTPUTS`]. Built by
    /// evaluating the loop equations on unit vectors (they are linear without nonlinear elements).
    pub fn closed_loop(&self) -> Result<StateSpace> {
        let n = self.n_states();
        let lin = Nonlinear::default();
        let mut a = DMatrix::zeros(n, n);
        let mut b = DMatrix::zeros(n, 3);
        let mut c = DMatrix::zeros(7, n);
        let mut d = DMatrix::zeros(7, 3);
        let mut x = vec![0.0; n];
        let mut xdot = vec![0.0; n];
        for j in 0..n {
            x[j] = 1.0;
            let z = self.eval(&x, [0.0; 3], &lin, &mut xdot);
            x[j] = 0.0;
            a.set_column(j, &nalgebra::DVector::from_column_slice(&xdot));
            c.set_column(j, &nalgebra::DVector::from_column_slice(&z));
        }
        for j in 0..3 {
            let mut w = [0.0; 3];
            w[j] = 1.0;
            let z = self.eval(&x, w, &lin, &mut xdot);
            b.set_column(j, &nalgebra::DVector::from_column_slice(&xdot));
            d.set_column(j, &nalgebra::DVector::from_column_slice(&z));
        }
        StateSpace::new(a, b, c, d, None)
    }

    /// The plant state with output derivatives `y0 = (y, y', ...)` (padded with zeros) at rest
    /// input: `O x = y0` with the observability matrix `O`.
    fn plant_state(&self, y0: &[f64]) -> Result<Vec<f64>> {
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
    fn max_rate(&self, a: &DMatrix<f64>, nl: &Nonlinear) -> Result<f64> {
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

    fn check_rk4(&self, a: &DMatrix<f64>, nl: &Nonlinear, h: f64, substeps: usize) -> Result<()> {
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
        self.simulate_until(spec, &super::Stop::default())
    }

    /// [`LoopSystem::simulate`], ended early with `Interrupted` when `stop` is set.
    pub fn simulate_until(&self, spec: &SimSpec, stop: &super::Stop) -> Result<SimOutput> {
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
        if let Integrator::Rk4 { substeps } = integrator {
            if substeps == 0 || substeps > 1_000_000 {
                return Err(Error::InvalidValue(format!(
                    "substeps must be in 1..=1000000, got {substeps}"
                )));
            }
        }
        let forces = nl.friction.is_some() || !nl.cogging.is_empty();
        let sampled_exact_ok = spec.sampling.is_some() && !forces;
        if integrator == Integrator::Exact && !nl.is_linear() && !sampled_exact_ok {
            return Err(Error::InvalidValue(
                "method='exact' needs an LTI loop (or, with Ts, an LTI plant); friction, cogging or continuous-time saturation need method='rk4'"
                    .into(),
            ));
        }
        let xp0 = self.plant_state(&spec.y0)?;
        match spec.sampling {
            None => self.run_continuous(spec, h, integrator, xp0, stop),
            Some((ts, method)) => self.run_sampled(spec, h, ts, method, integrator, xp0, stop),
        }
    }

    fn run_continuous(
        &self,
        spec: &SimSpec,
        h: f64,
        integrator: Integrator,
        xp0: Vec<f64>,
        stop: &super::Stop,
    ) -> Result<SimOutput> {
        let n = self.n_states();
        let len = spec.grid.len;
        let mut x = vec![0.0; n];
        x[..xp0.len()].copy_from_slice(&xp0);
        if let Some(o) = &self.observer {
            let xo = rest_state(&o.ss, dot(&self.plant.c, &xp0), false);
            let start = self.plant.n + self.controller.as_ref().map_or(0, |c| c.n);
            x[start..].copy_from_slice(&xo);
        }
        let w = |k: usize| [at(&spec.r, k), at(&spec.d, k), at(&spec.xi, k)];
        let mut out = super::output_buffers(&spec.record, len)?;
        let cl = self.closed_loop()?;
        match integrator {
            Integrator::Exact => {
                let foh = spec.hold == Hold::Foh;
                let (phi, g0, g1) = hold_matrices(cl.a(), cl.b(), h, foh)?;
                let sys = super::exact::Discrete {
                    phi: &phi,
                    g0: &g0,
                    g1: foh.then_some(&g1),
                    c: cl.c(),
                    d: cl.d(),
                };
                let w = [&spec.r[..], &spec.d[..], &spec.xi[..]];
                out = super::exact::run(&sys, &x, w, &spec.grid, &spec.record, stop)?;
            }
            Integrator::Rk4 { substeps } => {
                self.check_rk4(cl.a(), &spec.nonlinear, h, substeps)?;
                let hs = h / substeps as f64;
                let mut st = Rk4::new(n);
                for k in 0..len {
                    stop.check(k)?;
                    let wk = w(k);
                    let z = self.eval(&x, wk, &spec.nonlinear, &mut st.k1);
                    record(&mut out, z, &spec.record);
                    if k + 1 == len {
                        break;
                    }
                    let w1 = w(k + 1);
                    let at = |frac: f64| -> [f64; 3] {
                        match spec.hold {
                            Hold::Zoh => wk,
                            Hold::Foh => [0, 1, 2].map(|j| wk[j] + (w1[j] - wk[j]) * frac),
                        }
                    };
                    for s in 0..substeps {
                        let f0 = s as f64 / substeps as f64;
                        let df = 1.0 / substeps as f64;
                        st.step(&mut x, hs, |xs, frac, out| {
                            self.eval(xs, at(f0 + frac * df), &spec.nonlinear, out);
                        });
                    }
                    check_state(&x, k + 1, spec.grid.time(k + 1))?;
                }
            }
        }
        Ok(SimOutput { signals: out })
    }

    #[allow(clippy::too_many_arguments)]
    fn run_sampled(
        &self,
        spec: &SimSpec,
        h: f64,
        ts: f64,
        method: Method,
        integrator: Integrator,
        xp0: Vec<f64>,
        stop: &super::Stop,
    ) -> Result<SimOutput> {
        if !(ts.is_finite() && ts > 0.0) {
            return Err(Error::InvalidValue(format!(
                "Ts must be finite and > 0, got {ts}"
            )));
        }
        let ratio = ts / h;
        let every = ratio.round();
        if every < 1.0 || (ratio - every).abs() > 1e-6 * every {
            return Err(Error::InvalidValue(format!(
                "Ts = {ts:e} is not a multiple of the time step {h:e} (ratio {ratio}); choose t with a step that divides Ts"
            )));
        }
        let every = every as usize;
        let p = &self.plant;
        if p.d[0] != 0.0 {
            return Err(Error::Improper(
                "sampled data needs a strictly proper plant: y at the sampling instant may not depend on the command being computed".into(),
            ));
        }
        let ctrl = self
            .controller
            .as_ref()
            .map(|c| c2d(&c.ss, ts, method).map(Block::raw))
            .transpose()?;
        let obs = self
            .observer
            .as_ref()
            .map(|o| c2d(&o.ss, ts, method).map(Block::raw))
            .transpose()?;
        let nl = &spec.nonlinear;
        if let Some(o) = &obs {
            if 1.0 + o.d[0] <= 0.0 {
                return Err(Error::Numerical(format!(
                    "the discretised DOB has 1 - Q_d(z -> inf) = {} <= 0: the sampled loop is not well posed",
                    1.0 + o.d[0]
                )));
            }
        }
        let forces = nl.friction.is_some() || !nl.cogging.is_empty();
        let integrator = match integrator {
            Integrator::Exact if forces => {
                return Err(Error::InvalidValue(
                    "method='exact' needs an LTI plant; friction or cogging need method='rk4'"
                        .into(),
                ))
            }
            Integrator::Rk4 { .. } if !forces => Integrator::Exact,
            other => other,
        };
        let foh = spec.hold == Hold::Foh;
        let exact = match integrator {
            Integrator::Exact => Some(hold_matrices(p.ss.a(), p.ss.b(), h, foh)?),
            Integrator::Rk4 { substeps } => {
                self.check_rk4(p.ss.a(), nl, h, substeps)?;
                None
            }
        };
        let (nc, no) = (
            ctrl.as_ref().map_or(0, |c| c.n),
            obs.as_ref().map_or(0, |o| o.n),
        );
        let len = spec.grid.len;
        let mut xp = xp0;
        let mut xc = vec![0.0; nc];
        let mut xo = match &obs {
            Some(o) => rest_state(&o.ss, dot(&p.c, &xp), true),
            None => Vec::new(),
        };
        let mut tmp = vec![0.0; nc.max(no).max(p.n)];
        let (mut u, mut u_o, mut u_a, mut d_hat) = (0.0, 0.0, 0.0, 0.0);
        let mut out = super::output_buffers(&spec.record, len)?;
        let mut st = Rk4::new(p.n);
        let force = |xs: &[f64]| -> f64 {
            let v = self.v_row.as_ref().map_or(0.0, |row| dot(row, xs));
            nl.plant_force(dot(&p.c, xs), v)
        };
        for k in 0..len {
            stop.check(k)?;
            let (r, d, xi) = (at(&spec.r, k), at(&spec.d, k), at(&spec.xi, k));
            let y = dot(&p.c, &xp);
            let y_m = y + xi;
            if k % every == 0 {
                (u, u_o, u_a, d_hat) = Self::command(
                    ctrl.as_ref(),
                    obs.as_ref(),
                    y,
                    r,
                    xi,
                    &xc,
                    &xo,
                    nl.saturation,
                );
                if let Some(c) = &ctrl {
                    c.deriv(&xc, &[r - y_m], &mut tmp[..nc]);
                    xc.copy_from_slice(&tmp[..nc]);
                }
                if let Some(o) = &obs {
                    o.deriv(&xo, &[u_o, y_m], &mut tmp[..no]);
                    xo.copy_from_slice(&tmp[..no]);
                }
            }
            let z = [y, y_m, r - y_m, u_a, d_hat, u, u_o + d + force(&xp)];
            record(&mut out, z, &spec.record);
            if k + 1 == len {
                break;
            }
            let d1 = at(&spec.d, k + 1);
            match (&exact, integrator) {
                (Some((phi, g0, g1)), _) => {
                    let dd = if foh { d1 - d } else { 0.0 };
                    for i in 0..p.n {
                        let row = phi.row(i);
                        let mut acc = 0.0;
                        for j in 0..p.n {
                            acc += row[j] * xp[j];
                        }
                        tmp[i] = acc + g0[(i, 0)] * (u_o + d) + g1[(i, 0)] * dd;
                    }
                    xp.copy_from_slice(&tmp[..p.n]);
                }
                (None, Integrator::Rk4 { substeps }) => {
                    let hs = h / substeps as f64;
                    for s in 0..substeps {
                        let f0 = s as f64 / substeps as f64;
                        let df = 1.0 / substeps as f64;
                        st.step(&mut xp, hs, |xs, frac, dx| {
                            let dk = if foh {
                                d + (d1 - d) * (f0 + frac * df)
                            } else {
                                d
                            };
                            p.deriv(xs, &[u_o + dk + force(xs)], dx);
                        });
                    }
                }
                (None, Integrator::Exact) => unreachable!("exact stepping has its matrices"),
            }
            check_state(&xp, k + 1, spec.grid.time(k + 1))?;
        }
        Ok(SimOutput { signals: out })
    }
}

/// Scratch vectors of one RK4 step.
struct Rk4 {
    k1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    xs: Vec<f64>,
}

impl Rk4 {
    fn new(n: usize) -> Self {
        Self {
            k1: vec![0.0; n],
            k2: vec![0.0; n],
            k3: vec![0.0; n],
            k4: vec![0.0; n],
            xs: vec![0.0; n],
        }
    }

    /// One classical RK4 step of `x' = f(x, frac)` (`frac` in `[0, 1]` across the step).
    #[inline]
    fn step(&mut self, x: &mut [f64], h: f64, mut f: impl FnMut(&[f64], f64, &mut [f64])) {
        let n = x.len();
        f(x, 0.0, &mut self.k1);
        for i in 0..n {
            self.xs[i] = x[i] + 0.5 * h * self.k1[i];
        }
        f(&self.xs, 0.5, &mut self.k2);
        for i in 0..n {
            self.xs[i] = x[i] + 0.5 * h * self.k2[i];
        }
        f(&self.xs, 0.5, &mut self.k3);
        for i in 0..n {
            self.xs[i] = x[i] + h * self.k3[i];
        }
        f(&self.xs, 1.0, &mut self.k4);
        for i in 0..n {
            x[i] += h / 6.0 * (self.k1[i] + 2.0 * self.k2[i] + 2.0 * self.k3[i] + self.k4[i]);
        }
    }
}

/// A uniform time grid `t_k = t0 + k h`, `k = 0 .. len - 1`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grid {
    /// First time point.
    pub t0: f64,
    /// Step, > 0.
    pub h: f64,
    /// Number of time points, >= 2.
    pub len: usize,
}

impl Grid {
    /// The grid of the time points `t`, or an error naming the first offending index: `t`
    /// must be finite, strictly increasing and uniformly spaced (to 1e-6 of the step).
    pub fn from_times(t: &[f64]) -> Result<Self> {
        if t.len() < 2 {
            return Err(Error::InvalidValue(format!(
                "t needs at least 2 time points, got {}",
                t.len()
            )));
        }
        crate::error::check_finite("t", t)?;
        let n = t.len();
        let h = (t[n - 1] - t[0]) / (n - 1) as f64;
        // One vectorisable pass for the common case (four independent maxima): uniform within
        // 1e-6 h (plus the rounding of the times themselves) implies strictly increasing.
        let mut dev = [0.0f64; 4];
        let (a, b) = (&t[1..], &t[..n - 1]);
        for (ca, cb) in a.chunks(4).zip(b.chunks(4)) {
            for j in 0..ca.len() {
                let d = ((ca[j] - cb[j]) - h).abs();
                dev[j] = if d > dev[j] { d } else { dev[j] };
            }
        }
        let grid = Self {
            t0: t[0],
            h,
            len: n,
        };
        let tol = 1e-6 * h + 8.0 * f64::EPSILON * t[0].abs().max(t[n - 1].abs());
        if h > 0.0 && tol < 0.5 * h && dev.iter().all(|d| *d <= tol) {
            return Ok(grid);
        }
        if let Some(k) = (0..n - 1).find(|&k| t[k + 1] <= t[k]) {
            return Err(Error::InvalidValue(format!(
                "t must be strictly increasing, but t[{}] = {} <= t[{k}] = {}",
                k + 1,
                t[k + 1],
                t[k]
            )));
        }
        let k = (0..n - 1)
            .find(|&k| ((t[k + 1] - t[k]) - h).abs() > tol)
            .unwrap_or(0);
        Err(Error::InvalidValue(format!(
            "t must be uniformly spaced (step {h:e}), but t[{}] - t[{k}] = {:e}",
            k + 1,
            t[k + 1] - t[k]
        )))
    }

    /// Checks the fields of a grid built by hand.
    pub fn validate(&self) -> Result<()> {
        if !(self.t0.is_finite() && self.h.is_finite() && self.h > 0.0 && self.len >= 2) {
            return Err(Error::InvalidValue(format!(
                "a time grid needs finite t0, a finite step h > 0 and at least 2 points, got t0 = {}, h = {}, {} points",
                self.t0, self.h, self.len
            )));
        }
        Ok(())
    }

    /// `t_k`.
    #[inline]
    pub fn time(&self, k: usize) -> f64 {
        self.t0 + k as f64 * self.h
    }

    /// All time points.
    pub fn times(&self) -> Vec<f64> {
        (0..self.len).map(|k| self.time(k)).collect()
    }
}

/// The DOB's state at rest for a measurement held at `y` and no command (`u_o = 0`): what it
/// has converged to when the plant started at `y`, so that an initial position is not a step
/// into `Q P_n^-1`. `x = -A^-1 B_y y` (continuous) or `(I - Phi)^-1 Gamma_y y` (discrete); zero
/// when the observer has an integrator (no rest state) or `y = 0`.
fn rest_state(ss: &StateSpace, y: f64, discrete: bool) -> Vec<f64> {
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

/// `v[k]`, with an empty signal meaning zero.
#[inline]
fn at(v: &[f64], k: usize) -> f64 {
    v.get(k).copied().unwrap_or(0.0)
}

#[inline]
fn record(out: &mut [Vec<f64>; 7], z: [f64; 7], keep: &[bool; 7]) {
    for ((o, v), k) in out.iter_mut().zip(z).zip(keep) {
        if *k {
            o.push(v);
        }
    }
}

fn check_state(x: &[f64], k: usize, t: f64) -> Result<()> {
    if x.iter().all(|v| v.is_finite() && v.abs() < 1e150) {
        Ok(())
    } else {
        Err(Error::Numerical(format!(
            "the simulation diverged at step {k} (t = {t}): a state is no longer finite; the loop is unstable or the step too large"
        )))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::qfilter::{design_q, Prototype, QSpec, UnstableZeros};
    use crate::sim::signal::Friction;
    use crate::test_util::tf;

    fn grid(t_end: f64, n: usize) -> Grid {
        Grid {
            t0: 0.0,
            h: t_end / n as f64,
            len: n + 1,
        }
    }

    fn q_for(p: &TransferFunction, w: f64, n_i: usize) -> crate::qfilter::QFilter {
        let spec = QSpec {
            cutoff: Some(w),
            integrators: n_i,
            rel_degree: None,
            prototype: Prototype::Binomial,
            unstable_zeros: UnstableZeros::Auto,
        };
        design_q(p, &spec).unwrap()
    }

    #[test]
    fn exact_step_response_of_first_order_loop() {
        // P = 1/(s + a), C = k: y = k/(a + k) (1 - exp(-(a + k) t)) for a unit step r.
        let (a, k) = (2.0, 30.0);
        let sys = LoopSystem::new(
            &tf(&[1.0], &[a, 1.0]),
            LoopDob::None,
            Some(&tf(&[k], &[1.0])),
        )
        .unwrap();
        let mut spec = SimSpec::new(grid(1.0, 1000));
        spec.r = vec![1.0; spec.grid.len];
        let out = sys.simulate(&spec).unwrap();
        for (t, y) in spec.grid.times().iter().zip(&out.signals[0]) {
            let want = k / (a + k) * (1.0 - (-(a + k) * t).exp());
            assert!((y - want).abs() < 1e-14, "t = {t}: {y} vs {want}");
        }
    }

    #[test]
    fn a_set_stop_flag_ends_every_stepper() {
        use std::sync::atomic::AtomicBool;
        use std::sync::Arc;
        let sys = LoopSystem::new(
            &tf(&[1.0], &[2.0, 1.0]),
            LoopDob::None,
            Some(&tf(&[30.0], &[1.0])),
        )
        .unwrap();
        let stop = super::super::Stop::new(Arc::new(AtomicBool::new(true)));
        let mut spec = SimSpec::new(grid(1.0, 10_000));
        spec.r = vec![1.0; spec.grid.len];
        for integrator in [None, Some(Integrator::Rk4 { substeps: 1 })] {
            spec.integrator = integrator;
            assert!(matches!(
                sys.simulate_until(&spec, &stop),
                Err(Error::Interrupted(_))
            ));
            // an unset flag changes nothing
            let free = super::super::Stop::new(Arc::new(AtomicBool::new(false)));
            assert_eq!(
                sys.simulate_until(&spec, &free).unwrap().signals,
                sys.simulate(&spec).unwrap().signals
            );
        }
        spec.integrator = None;
        spec.sampling = Some((1e-3, Method::Zoh));
        assert!(matches!(
            sys.simulate_until(&spec, &stop),
            Err(Error::Interrupted(_))
        ));
    }

    #[test]
    fn separation_and_disturbance_step_closed_forms() {
        // P = P_n = 1/(m s), Q = 1/(tau s + 1), C = kp. r -> y is the loop without DOB:
        // 1 - exp(-a t), a = kp/m. A unit step d gives Y = tau/((tau s + 1)(m s + kp)):
        // y = (exp(-a t) - exp(-t/tau)) / (m (1/tau - a)).
        let (m, tau, kp) = (2.0, 1e-2, 30.0);
        let p = tf(&[1.0], &[0.0, m]);
        let q = q_for(&p, 1.0 / tau, 1);
        let c = tf(&[kp], &[1.0]);
        let sys = LoopSystem::new(&p, LoopDob::Def(Dob::Def(&q)), Some(&c)).unwrap();
        let a = kp / m;
        let mut spec = SimSpec::new(grid(0.5, 5000));
        spec.r = vec![1.0; spec.grid.len];
        let out = sys.simulate(&spec).unwrap();
        for (t, y) in spec.grid.times().iter().zip(&out.signals[0]) {
            assert!((y - (1.0 - (-a * t).exp())).abs() < 1e-13, "t = {t}: {y}");
        }
        let mut spec = SimSpec::new(grid(0.5, 5000));
        spec.d = vec![1.0; spec.grid.len];
        let out = sys.simulate(&spec).unwrap();
        for (t, y) in spec.grid.times().iter().zip(&out.signals[0]) {
            let want = ((-a * t).exp() - (-t / tau).exp()) / (m * (1.0 / tau - a));
            assert!((y - want).abs() < 1e-14, "t = {t}: {y} vs {want}");
        }
    }

    #[test]
    fn internal_model_principle() {
        // Section 2.3: n_i integrators reject a polynomial disturbance of degree n_i - 1 exactly.
        let p = tf(&[1.0], &[0.0, 0.0, 0.5]);
        let c = tf(&[400.0, 40.0], &[1.0, 1e-3]);
        let mut spec = SimSpec::new(grid(4.0, 4000));
        spec.d = spec.grid.times(); // a unit ramp
        let end = |n_i| {
            let q = q_for(&p, 200.0, n_i);
            let sys = LoopSystem::new(&p, LoopDob::Def(Dob::Def(&q)), Some(&c)).unwrap();
            let y = *sys.simulate(&spec).unwrap().signals[0].last().unwrap();
            // final value of a unit ramp through H_dy = N / Delta with N(0) = 0: N'(0) / Delta(0)
            let l = crate::def::loop_tfs(&p, Dob::Def(&q), Some(&c)).unwrap();
            let (n, d) = (l.h_dy.num().coeffs(), l.h_dy.den().coeffs());
            assert_eq!(n[0], 0.0);
            (y, n.get(1).copied().unwrap_or(0.0) / d[0])
        };
        let ((one, want), (two, _)) = (end(1), end(2));
        assert!(
            want.abs() > 1e-6 && (one - want).abs() < 1e-9 * want.abs(),
            "{one} vs {want}"
        );
        assert!(two.abs() < 1e-12, "n_i = 2 rejects the ramp: {two}");
    }

    #[test]
    fn rk4_and_sampled_converge_to_exact() {
        let p = tf(&[1.0], &[0.0, 0.0, 0.5]);
        let c = tf(&[400.0, 40.0], &[1.0, 1e-3]);
        let q = q_for(&p, 200.0, 1);
        let sys = LoopSystem::new(&p, LoopDob::Def(Dob::Def(&q)), Some(&c)).unwrap();
        let spec = |n| {
            let mut spec = SimSpec::new(grid(0.2, n));
            spec.r = spec.grid.times().iter().map(|t| (5.0 * t).sin()).collect();
            spec.d = vec![1.0; spec.grid.len];
            spec
        };
        let coarse = spec(1000);
        let exact = sys.simulate(&coarse).unwrap().signals[0].clone();
        let rk = |substeps| {
            let mut rk = coarse.clone();
            rk.integrator = Some(Integrator::Rk4 { substeps });
            max_diff(&sys.simulate(&rk).unwrap().signals[0], &exact)
        };
        // fourth order: halving the step divides the error by about 16
        let (r1, r2) = (rk(1), rk(2));
        assert!(r1 < 1e-7 && r2 < r1 / 12.0, "{r1} {r2}");
        let fine = spec(20000);
        let exact = sys.simulate(&fine).unwrap().signals[0].clone();
        let err = |ts: f64| {
            let mut s = fine.clone();
            s.sampling = Some((ts, Method::Zoh));
            max_diff(&sys.simulate(&s).unwrap().signals[0], &exact)
        };
        // sampling is first order in Ts
        let (e1, e2, e3) = (err(1e-3), err(1e-4), err(1e-5));
        let ymax = exact.iter().fold(0.0f64, |a, b| a.max(b.abs()));
        assert!(
            e2 < e1 / 5.0 && e3 < e2 / 5.0 && e3 < 2e-3 * ymax,
            "{e1} {e2} {e3} {ymax}"
        );
    }

    fn max_diff(a: &[f64], b: &[f64]) -> f64 {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    }

    #[test]
    fn generic_filter_equals_designed_q() {
        let p = tf(&[1.0], &[0.0, 0.0, 0.5]);
        let q = q_for(&p, 200.0, 1);
        let c = tf(&[400.0, 40.0], &[1.0, 1e-3]);
        let a = LoopSystem::new(&p, LoopDob::Def(Dob::Def(&q)), Some(&c)).unwrap();
        let filt = Dob::Filter {
            q: q.tf(),
            nominal: &p,
        };
        let b = LoopSystem::new(&p, LoopDob::Def(filt), Some(&c)).unwrap();
        let mut spec = SimSpec::new(grid(1.0, 1000));
        spec.d = vec![1.0; spec.grid.len];
        let (ya, yb) = (a.simulate(&spec).unwrap(), b.simulate(&spec).unwrap());
        assert!(max_diff(&ya.signals[0], &yb.signals[0]) < 1e-12);
        assert!(max_diff(&ya.signals[4], &yb.signals[4]) < 1e-9);
    }

    #[test]
    fn bad_input() {
        let p = tf(&[1.0], &[0.0, 0.0, 0.5]);
        let sys = LoopSystem::new(&p, LoopDob::None, Some(&tf(&[4.0, 4.0], &[1.0, 1e-2]))).unwrap();
        let run = |t: Vec<f64>| Grid::from_times(&t).and_then(|g| sys.simulate(&SimSpec::new(g)));
        assert!(
            matches!(run(vec![0.0, 1.0, 1.0]), Err(Error::InvalidValue(m)) if m.contains("strictly increasing"))
        );
        assert!(
            matches!(run(vec![0.0, 1.0, 3.0]), Err(Error::InvalidValue(m)) if m.contains("uniformly"))
        );
        assert!(matches!(run(vec![0.0]), Err(Error::InvalidValue(_))));
        let mut s = SimSpec::new(grid(1.0, 100));
        s.d = vec![0.0; 100];
        assert!(matches!(sys.simulate(&s), Err(Error::Dimension(_))));
        let mut s = SimSpec::new(grid(1.0, 100));
        s.r = vec![0.0; 101];
        s.r[3] = f64::NAN;
        assert!(matches!(sys.simulate(&s), Err(Error::InvalidValue(m)) if m.contains("index 3")));
        let mut s = SimSpec::new(grid(1.0, 100));
        s.sampling = Some((0.015, Method::Zoh));
        assert!(matches!(sys.simulate(&s), Err(Error::InvalidValue(m)) if m.contains("multiple")));
        // a fast mode for RK4: derivative filter at 1e-2 s with h = 0.1 s
        let mut s = SimSpec::new(grid(1.0, 10));
        s.integrator = Some(Integrator::Rk4 { substeps: 1 });
        let err = sys.simulate(&s).unwrap_err();
        assert!(
            matches!(&err, Error::Numerical(m) if m.contains("2.5") && m.contains("substeps")),
            "{err}"
        );
        s.integrator = Some(Integrator::Rk4 { substeps: 100 });
        assert!(sys.simulate(&s).is_ok());
        // friction needs the velocity: a relative-degree-1 plant has it only through the input
        let p1 = tf(&[1.0], &[1.0, 1.0]);
        let sys1 = LoopSystem::new(&p1, LoopDob::None, None).unwrap();
        let mut s = SimSpec::new(grid(1.0, 10));
        s.nonlinear.friction = Some(Friction {
            coulomb: 1.0,
            viscous: 0.0,
            smoothing: None,
        });
        assert!(
            matches!(sys1.simulate(&s), Err(Error::InvalidValue(m)) if m.contains("relative degree"))
        );
        // an algebraic loop: P = 1, C = -1
        let e = LoopSystem::new(
            &tf(&[1.0], &[1.0]),
            LoopDob::None,
            Some(&tf(&[-1.0], &[1.0])),
        );
        assert!(matches!(e, Err(Error::Improper(m)) if m.contains("algebraic loop")));
        // an improper controller
        let e = LoopSystem::new(&p, LoopDob::None, Some(&tf(&[1.0, 1.0], &[1.0])));
        assert!(matches!(e, Err(Error::Improper(_))));
    }

    #[test]
    fn initial_position_with_a_dob_at_the_setpoint_stays_put() {
        let p = tf(&[1.0], &[0.0, 0.0, 0.5]);
        let q = q_for(&p, 200.0, 1);
        let c = tf(&[400.0, 40.0], &[1.0, 1e-3]);
        let sys = LoopSystem::new(&p, LoopDob::Def(Dob::Def(&q)), Some(&c)).unwrap();
        for sampling in [None, Some((1e-3, Method::Zoh))] {
            let mut spec = SimSpec::new(grid(0.5, 500));
            spec.r = vec![0.3; 501];
            spec.y0 = vec![0.3];
            spec.sampling = sampling;
            let out = sys.simulate(&spec).unwrap();
            let dev = out.signals[0]
                .iter()
                .fold(0.0f64, |a, y| a.max((y - 0.3).abs()));
            let dhat = out.signals[4].iter().fold(0.0f64, |a, d| a.max(d.abs()));
            assert!(dev < 1e-12 && dhat < 1e-9, "{sampling:?}: {dev} {dhat}");
        }
    }

    #[test]
    fn divergence_names_the_step() {
        // P = 1/(s - 1) open loop with u_a = r = 0 and y(0) = 1 grows like e^t: overflow.
        let sys = LoopSystem::new(&tf(&[1.0], &[-50.0, 1.0]), LoopDob::None, None).unwrap();
        let mut s = SimSpec::new(grid(100.0, 1000));
        s.y0 = vec![1.0];
        let err = sys.simulate(&s).unwrap_err();
        assert!(
            matches!(&err, Error::Numerical(m) if m.contains("diverged at step")),
            "{err}"
        );
    }
}
