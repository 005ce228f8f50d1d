//! The sampled-data DOB loop: controller and DOB discretised (zoh or tustin), or given in
//! discrete time, updated every `Ts` with their outputs held, the plant continuous between
//! samples; an optional delay line between the applied command and the plant input.

// Index loops over small dense row-major matrices say what they compute more plainly than zips.
#![allow(clippy::needless_range_loop)]

use super::loop_system::{
    at, check_state, delay_steps, dot, record, rest_state, Block, Hold, LoopSystem, SimOutput,
    SimSpec,
};
use crate::discrete::{c2d, hold_matrices, Method};
use crate::error::{Error, Result};
use crate::exec::Stop;
use crate::ode::{Integrator, Rk4};

impl LoopSystem {
    pub(super) fn run_sampled(
        &self,
        spec: &SimSpec,
        h: f64,
        (ts, method): (f64, Method),
        integrator: Integrator,
        xp0: Vec<f64>,
        stop: &Stop,
    ) -> Result<SimOutput> {
        if !(ts.is_finite() && ts > 0.0) {
            return Err(Error::InvalidValue(format!(
                "dt must be finite and > 0, got {ts}"
            )));
        }
        let ratio = ts / h;
        let every = ratio.round();
        if every < 1.0 || (ratio - every).abs() > 1e-6 * every {
            return Err(Error::InvalidValue(format!(
                "dt = {ts:e} is not a multiple of the step of t, {h:e} (ratio {ratio}); choose t with a step that divides dt"
            )));
        }
        let every = every as usize;
        let p = &self.plant;
        if p.d[0] != 0.0 {
            return Err(Error::Improper(
                "sampled data needs a strictly proper plant: y at the sampling instant may not depend on the command being computed".into(),
            ));
        }
        // blocks given in discrete time run as they are; continuous ones are discretised here
        let sampled = |b: &Block| -> Result<Block> {
            match b.h {
                Some(_) => Ok(b.clone()),
                None => c2d(&b.ss, ts, method).map(Block::raw),
            }
        };
        let ctrl = self.controller.as_ref().map(sampled).transpose()?;
        let obs = self.observer.as_ref().map(sampled).transpose()?;
        // the delay line: the command applied at step k reaches the plant at step k + steps
        let mut line = vec![0.0; delay_steps(spec, h)?];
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
            Integrator::SemiImplicitEuler => unreachable!("refused by simulate_until"),
        };
        let (nc, no) = (
            ctrl.as_ref().map_or(0, |c| c.n),
            obs.as_ref().map_or(0, |o| o.n),
        );
        let len = spec.grid.len;
        let mut xp = xp0;
        let mut xc = vec![0.0; nc];
        let mut xo = match &obs {
            // at rest: x = A x + B w (shift form), A x + B w = 0 (delta form)
            Some(o) => rest_state(&o.ss, dot(&p.c, &xp), o.h.is_none()),
            None => Vec::new(),
        };
        let mut tmp = vec![0.0; nc.max(no).max(p.n)];
        let (mut u, mut u_o, mut u_a, mut d_hat) = (0.0, 0.0, 0.0, 0.0);
        let mut out = super::output_buffers(&spec.record, len)?;
        let mut st = Rk4::<Vec<f64>>::new(p.n);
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
                    ctrl.as_ref().map(|c| (c, &xc[..])),
                    obs.as_ref().map(|o| (o, &xo[..])),
                    [y, r, xi],
                    nl.saturation,
                );
                if let Some(c) = &ctrl {
                    c.update(&mut xc, &[r - y_m], &mut tmp);
                }
                if let Some(o) = &obs {
                    o.update(&mut xo, &[u_o, y_m], &mut tmp);
                }
            }
            let u_in = match line.len() {
                0 => u_o,
                n => std::mem::replace(&mut line[k % n], u_o),
            };
            let z = [y, y_m, r - y_m, u_a, d_hat, u, u_in + d + force(&xp)];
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
                        tmp[i] = acc + g0[(i, 0)] * (u_in + d) + g1[(i, 0)] * dd;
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
                            p.deriv(xs, &[u_in + dk + force(xs)], dx);
                            Ok(())
                        })?;
                    }
                }
                (None, Integrator::Exact) => unreachable!("exact stepping has its matrices"),
                (None, Integrator::SemiImplicitEuler) => unreachable!("refused by simulate_until"),
            }
            check_state(&xp, k + 1, spec.grid.time(k + 1))?;
        }
        Ok(SimOutput { signals: out })
    }
}
