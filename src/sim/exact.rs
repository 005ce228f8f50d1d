//! The exact stepper of an LTI loop, `x[k+1] = Phi x[k] + Gamma0 w[k] + Gamma1 (w[k+1] - w[k])`,
//! with the state size a compile-time constant: the state lives in registers and the update
//! vectorises across rows (column-wise accumulation, no reductions). Sizes above 16 are padded
//! with zero states, which stay exactly zero.

// Index loops over fixed-size arrays are the kernel; zips would hide the column-wise layout.
#![allow(clippy::needless_range_loop)]

use nalgebra::DMatrix;

use super::grid::Grid;
use super::Stop;
use crate::error::{Error, Result};

/// The discretised loop and what to record: rows 0 (`y`), 3 (`u_a`) and 5 (`u`) of `C`, `D` give
/// the rest of the signals exactly (`y_m = y + xi`, `e = r - y_m`, `d_hat = u_a - u`, `u_p = u + d`).
pub(crate) struct Discrete<'a> {
    pub phi: &'a DMatrix<f64>,
    pub g0: &'a DMatrix<f64>,
    pub g1: Option<&'a DMatrix<f64>>,
    pub c: &'a DMatrix<f64>,
    pub d: &'a DMatrix<f64>,
}

/// One run: from `x0` with inputs `w = (r, d, xi)` (empty = zero) on the grid `t`, recording
/// the signals in `keep`.
#[derive(Clone, Copy)]
pub(crate) struct Run<'a> {
    pub x0: &'a [f64],
    pub w: [&'a [f64]; 3],
    pub t: &'a Grid,
    pub keep: &'a [bool; 7],
    pub stop: &'a Stop,
}

/// Steps `sys` through `run`; returns the seven signals (those not kept empty).
pub(crate) fn run(sys: &Discrete<'_>, run: Run<'_>) -> Result<[Vec<f64>; 7]> {
    // The state size is a compile-time constant of the kernel (the update unrolls and stays
    // in registers): one copy per size up to 8 (the DOB loops of the paper have 3 to 8
    // states; padding a 6-state loop to 8 cost 12-20 %), zero-padded powers of two above.
    match sys.phi.nrows() {
        0 | 1 => kernel::<1>(sys, run),
        2 => kernel::<2>(sys, run),
        3 => kernel::<3>(sys, run),
        4 => kernel::<4>(sys, run),
        5 => kernel::<5>(sys, run),
        6 => kernel::<6>(sys, run),
        7 => kernel::<7>(sys, run),
        8 => kernel::<8>(sys, run),
        9..=16 => kernel::<16>(sys, run),
        17..=32 => kernel::<32>(sys, run),
        33..=64 => kernel::<64>(sys, run),
        _ => Err(Error::InvalidValue(format!(
            "the exact stepper handles loops of up to 64 states, this one has {}; use method='rk4'",
            sys.phi.nrows()
        ))),
    }
}

fn kernel<const N: usize>(sys: &Discrete<'_>, run: Run<'_>) -> Result<[Vec<f64>; 7]> {
    let Run {
        x0,
        w,
        t,
        keep,
        stop,
    } = run;
    let n = sys.phi.nrows();
    let len = t.len;
    let zeros = vec![
        0.0;
        if w.iter().any(|v| v.is_empty()) {
            len
        } else {
            0
        }
    ];
    let w = w.map(|v| if v.is_empty() { &zeros[..] } else { &v[..len] });
    // column-major copies padded to N
    let mut phi = [[0.0; N]; N];
    for j in 0..n {
        for i in 0..n {
            phi[j][i] = sys.phi[(i, j)];
        }
    }
    // inputs that are not identically zero, with their Gamma0 / Gamma1 columns
    let active: Vec<(usize, [f64; N], [f64; N])> = (0..3)
        .filter(|&j| !std::ptr::eq(w[j], &zeros[..]) && w[j].iter().any(|v| *v != 0.0))
        .map(|j| {
            let mut g0 = [0.0; N];
            let mut g1 = [0.0; N];
            for i in 0..n {
                g0[i] = sys.g0[(i, j)];
                g1[i] = sys.g1.map_or(0.0, |g| g[(i, j)]);
            }
            (j, g0, g1)
        })
        .collect();
    let rows = [0usize, 3, 5].map(|r| {
        let mut c = [0.0; N];
        for i in 0..n {
            c[i] = sys.c[(r, i)];
        }
        (c, [0, 1, 2].map(|j| sys.d[(r, j)]))
    });
    // y feeds y, y_m, e; u_a feeds u_a, d_hat; u feeds d_hat, u, u_p
    let need = [
        keep[0] || keep[1] || keep[2],
        keep[3] || keep[4],
        keep[4] || keep[5] || keep[6],
    ];
    let mut x = [0.0; N];
    x[..n].copy_from_slice(x0);
    let mut out = super::output_buffers(keep, len)?;
    for k in 0..len {
        stop.check(k)?;
        let wk = [w[0][k], w[1][k], w[2][k]];
        let [y, u_a, u] = [0, 1, 2].map(|r| {
            if !need[r] {
                return 0.0;
            }
            let (c, d) = &rows[r];
            let mut acc = d[0] * wk[0] + d[1] * wk[1] + d[2] * wk[2];
            for i in 0..N {
                acc += c[i] * x[i];
            }
            acc
        });
        let [r, d, xi] = wk;
        let z = [y, y + xi, r - (y + xi), u_a, u_a - u, u, u + d];
        for ((o, v), keep) in out.iter_mut().zip(z).zip(keep) {
            if *keep {
                o.push(v);
            }
        }
        if k + 1 == len {
            break;
        }
        // two partial sums halve the dependency chain x[k] -> x[k+1], the critical path
        let (mut xn, mut xb) = ([0.0; N], [0.0; N]);
        for j in (0..N - N % 2).step_by(2) {
            let (xj, xj1) = (x[j], x[j + 1]);
            for i in 0..N {
                xn[i] += phi[j][i] * xj;
                xb[i] += phi[j + 1][i] * xj1;
            }
        }
        if N % 2 == 1 {
            let xj = x[N - 1];
            for i in 0..N {
                xn[i] += phi[N - 1][i] * xj;
            }
        }
        for i in 0..N {
            xn[i] += xb[i];
        }
        for (j, g0, g1) in &active {
            let wj = wk[*j];
            for i in 0..N {
                xn[i] += g0[i] * wj;
            }
            if sys.g1.is_some() {
                let dw = w[*j][k + 1] - wj;
                for i in 0..N {
                    xn[i] += g1[i] * dw;
                }
            }
        }
        // an unstable loop overflows to inf / NaN, which the sum carries
        if !xn.iter().sum::<f64>().is_finite() {
            return Err(Error::Numerical(format!(
                "the simulation diverged at step {} (t = {}): a state overflowed; the loop is unstable",
                k + 1,
                t.time(k + 1)
            )));
        }
        x = xn;
    }
    Ok(out)
}
