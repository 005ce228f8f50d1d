//! The continuous-time DOB loop stepped on its grid: the exact discretisation of the LTI loop
//! (the kernel in `exact`), or RK4 with forces and saturation.

// Index loops over small dense row-major matrices say what they compute more plainly than zips.
#![allow(clippy::needless_range_loop)]

use super::loop_system::{
    at, check_state, delay_steps, dot, record, rest_state, Hold, LoopSystem, SimOutput, SimSpec,
};
use crate::discrete::hold_matrices;
use crate::error::Result;
use crate::exec::Stop;
use crate::ode::{Integrator, Rk4};

impl LoopSystem {
    pub(super) fn run_continuous(
        &self,
        spec: &SimSpec,
        h: f64,
        integrator: Integrator,
        xp0: Vec<f64>,
        stop: &Stop,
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
        let steps = delay_steps(spec, h)?;
        if steps > 0 {
            return self.run_delayed(spec, h, integrator, x, steps, stop);
        }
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
                let run = super::exact::Run {
                    x0: &x,
                    w,
                    t: &spec.grid,
                    keep: &spec.record,
                    stop,
                };
                out = super::exact::run(&sys, run)?;
            }
            Integrator::Rk4 { substeps } => {
                self.check_rk4(cl.a(), &spec.nonlinear, h, substeps)?;
                let hs = h / substeps as f64;
                let mut st = Rk4::<Vec<f64>>::new(n);
                let mut xdot = vec![0.0; n];
                for k in 0..len {
                    stop.check(k)?;
                    let wk = w(k);
                    let z = self.eval(&x, wk, &spec.nonlinear, &mut xdot);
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
                            Ok(())
                        })?;
                    }
                    check_state(&x, k + 1, spec.grid.time(k + 1))?;
                }
            }
            Integrator::SemiImplicitEuler => unreachable!("refused by simulate_until"),
        }
        Ok(SimOutput { signals: out })
    }

    /// The continuous loop with a delay line of `steps` grid steps at the plant input: the
    /// plant receives the command of `steps` steps earlier (zero before), held over each step
    /// (`hold = "zoh"`) or interpolated between grid points (`"foh"`). Exact for that signal:
    /// the loop with its plant input cut ([`LoopSystem::cut_loop`]) is stepped by its exact
    /// discretisation, or by RK4 with forces.
    fn run_delayed(
        &self,
        spec: &SimSpec,
        h: f64,
        integrator: Integrator,
        mut x: Vec<f64>,
        steps: usize,
        stop: &Stop,
    ) -> Result<SimOutput> {
        let n = self.n_states();
        let len = spec.grid.len;
        let foh = spec.hold == Hold::Foh;
        let cut = self.cut_loop()?;
        let mut applied: Vec<f64> = Vec::with_capacity(len);
        // the delayed command at step k, once the command of step k - steps is known
        let v = |applied: &[f64], k: usize| {
            k.checked_sub(steps)
                .and_then(|j| applied.get(j).copied())
                .unwrap_or(0.0)
        };
        let w = |k: usize| [at(&spec.r, k), at(&spec.d, k), at(&spec.xi, k)];
        let mut out = super::output_buffers(&spec.record, len)?;
        let mut tmp = vec![0.0; n];
        match integrator {
            Integrator::Exact => {
                let (phi, g0, g1) = hold_matrices(cut.a(), cut.b(), h, foh)?;
                let (c, d) = (cut.c(), cut.d());
                for k in 0..len {
                    stop.check(k)?;
                    let wk = w(k);
                    let inputs = [wk[0], wk[1], wk[2], v(&applied, k)];
                    let mut z = [0.0; 8];
                    for (i, zi) in z.iter_mut().enumerate() {
                        let mut acc = 0.0;
                        for j in 0..n {
                            acc += c[(i, j)] * x[j];
                        }
                        for (j, wj) in inputs.iter().enumerate() {
                            acc += d[(i, j)] * wj;
                        }
                        *zi = acc;
                    }
                    applied.push(z[7]);
                    record(&mut out, std::array::from_fn(|i| z[i]), &spec.record);
                    if k + 1 == len {
                        break;
                    }
                    let w1 = w(k + 1);
                    let next = [w1[0], w1[1], w1[2], v(&applied, k + 1)];
                    for i in 0..n {
                        let mut acc = 0.0;
                        for j in 0..n {
                            acc += phi[(i, j)] * x[j];
                        }
                        for j in 0..4 {
                            acc += g0[(i, j)] * inputs[j];
                            if foh {
                                acc += g1[(i, j)] * (next[j] - inputs[j]);
                            }
                        }
                        tmp[i] = acc;
                    }
                    x.copy_from_slice(&tmp);
                    check_state(&x, k + 1, spec.grid.time(k + 1))?;
                }
            }
            Integrator::Rk4 { substeps } => {
                self.check_rk4(cut.a(), &spec.nonlinear, h, substeps)?;
                let hs = h / substeps as f64;
                let mut st = Rk4::<Vec<f64>>::new(n);
                let mut xdot = vec![0.0; n];
                let nl = &spec.nonlinear;
                for k in 0..len {
                    stop.check(k)?;
                    let wk = w(k);
                    let vk = v(&applied, k);
                    let (z, u_o) = self.eval_delayed(&x, wk, nl, &mut xdot, Some(vk));
                    applied.push(u_o);
                    record(&mut out, z, &spec.record);
                    if k + 1 == len {
                        break;
                    }
                    let (w1, v1) = (w(k + 1), v(&applied, k + 1));
                    let at = |frac: f64| -> ([f64; 3], f64) {
                        if foh {
                            let wi = [0, 1, 2].map(|j| wk[j] + (w1[j] - wk[j]) * frac);
                            (wi, vk + (v1 - vk) * frac)
                        } else {
                            (wk, vk)
                        }
                    };
                    for s in 0..substeps {
                        let f0 = s as f64 / substeps as f64;
                        let df = 1.0 / substeps as f64;
                        st.step(&mut x, hs, |xs, frac, dx| {
                            let (wi, vi) = at(f0 + frac * df);
                            self.eval_delayed(xs, wi, nl, dx, Some(vi));
                            Ok(())
                        })?;
                    }
                    check_state(&x, k + 1, spec.grid.time(k + 1))?;
                }
            }
            Integrator::SemiImplicitEuler => unreachable!("refused by simulate_until"),
        }
        Ok(SimOutput { signals: out })
    }
}
