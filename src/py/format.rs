//! Text and LaTeX rendering of polynomials for `__str__` and `_repr_latex_`.

use crate::poly::Poly;

/// A coefficient in `%g` style with 6 significant digits.
fn g(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let exp = v.abs().log10().floor() as i32;
    if (-4..6).contains(&exp) {
        let decimals = (5 - exp).max(0) as usize;
        let s = format!("{v:.decimals$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        let s = format!("{v:.5e}");
        let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
        let m = if m.contains('.') {
            m.trim_end_matches('0').trim_end_matches('.')
        } else {
            m
        };
        format!("{m}e{e}")
    }
}

/// `3 s^2 - 2 s + 1` (`latex` gives `3 s^{2} - 2 s + 1` with `\times 10^{k}` exponents).
pub(crate) fn poly(p: &Poly, var: &str, latex: bool) -> String {
    let c = p.coeffs();
    let mut out = String::new();
    for k in (0..c.len()).rev() {
        let v = c[k];
        if v == 0.0 && !(k == 0 && out.is_empty()) {
            continue;
        }
        let sign = if v < 0.0 { "-" } else { "+" };
        let mag = v.abs();
        let mut coef = if mag == 1.0 && k > 0 {
            String::new()
        } else {
            g(mag)
        };
        if latex {
            coef = latex_exponent(&coef);
        }
        let term = match (k, coef.is_empty()) {
            (0, _) => coef,
            (1, true) => var.to_string(),
            (1, false) => format!("{coef} {var}"),
            (_, true) if latex => format!("{var}^{{{k}}}"),
            (_, true) => format!("{var}^{k}"),
            (_, false) if latex => format!("{coef} {var}^{{{k}}}"),
            (_, false) => format!("{coef} {var}^{k}"),
        };
        if out.is_empty() {
            if sign == "-" {
                out.push('-');
            }
            out.push_str(&term);
        } else {
            out.push_str(&format!(" {sign} {term}"));
        }
    }
    out
}

/// `1.5e-7` as `1.5 \times 10^{-7}` (other numbers unchanged).
fn latex_exponent(s: &str) -> String {
    match s.split_once('e') {
        Some((m, e)) => format!("{m} \\times 10^{{{}}}", e.parse::<i32>().unwrap_or(0)),
        None => s.to_string(),
    }
}

/// A matrix as a LaTeX `bmatrix` of `%g`-style entries (an empty matrix as `[\,]`).
pub(crate) fn matrix_latex(m: &nalgebra::DMatrix<f64>) -> String {
    if m.is_empty() {
        return "[\\,]".into();
    }
    let rows: Vec<String> = (0..m.nrows())
        .map(|i| {
            let cells: Vec<String> = m
                .row(i)
                .iter()
                .map(|&v| {
                    let t = latex_exponent(&g(v.abs()));
                    if v < 0.0 {
                        format!("-{t}")
                    } else {
                        t
                    }
                })
                .collect();
            cells.join(" & ")
        })
        .collect();
    format!(
        "\\begin{{bmatrix}} {} \\end{{bmatrix}}",
        rows.join(" \\\\ ")
    )
}

/// A Python list literal of the descending coefficients, round-trippable.
pub(crate) fn list(v: &[f64]) -> String {
    let items: Vec<String> = v.iter().map(|x| format!("{x:?}")).collect();
    format!("[{}]", items.join(", "))
}
