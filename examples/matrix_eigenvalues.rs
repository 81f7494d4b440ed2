//! Eigenvalues of dense square matrices written as text (one row per line, numbers separated
//! by tabs or spaces), for reading another program's Jacobian the way `dycurv stability`
//! reads its own: each file's eigenvalues as CSV `file,re,im,frequency_hz,damping_ratio`,
//! sorted by increasing damping ratio. Used by `benches/dytsi/compare.sh` on DYTSI's
//! Jacobian dumps.
//!
//! ```sh
//! cargo run --profile test --example matrix_eigenvalues -- jac-1.dat jac-3.dat > eigenvalues.csv
//! ```

use faer::Mat;
use std::error::Error;

fn read_matrix(path: &str) -> Result<Mat<f64>, Box<dyn Error>> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{path}: {e}"))?;
    let mut rows: Vec<Vec<f64>> = Vec::new();
    for (k, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let row = line
            .split_whitespace()
            .map(|t| {
                t.parse::<f64>()
                    .map_err(|e| format!("{path}:{}: {t:?}: {e}", k + 1))
            })
            .collect::<Result<Vec<f64>, String>>()?;
        rows.push(row);
    }
    let n = rows.len();
    if n == 0 {
        return Err(format!("{path}: no rows").into());
    }
    if let Some((k, r)) = rows.iter().enumerate().find(|(_, r)| r.len() != n) {
        return Err(format!(
            "{path}: row {} has {} entries, the matrix {n} rows (not square)",
            k + 1,
            r.len()
        )
        .into());
    }
    Ok(Mat::from_fn(n, n, |i, j| rows[i][j]))
}

fn main() -> Result<(), Box<dyn Error>> {
    let files: Vec<String> = std::env::args().skip(1).collect();
    if files.is_empty() {
        return Err("usage: matrix_eigenvalues FILE...".into());
    }
    println!("file,re,im,frequency_hz,damping_ratio");
    for f in &files {
        let a = read_matrix(f)?;
        let ev = a
            .eigenvalues()
            .map_err(|e| format!("{f}: eigenvalues: {e:?}"))?;
        let mut rows: Vec<(f64, f64, f64)> = ev
            .iter()
            .map(|l| {
                let mag = (l.re * l.re + l.im * l.im).sqrt();
                (l.re, l.im, if mag > 0.0 { -l.re / mag } else { 0.0 })
            })
            .collect();
        rows.sort_by(|a, b| a.2.total_cmp(&b.2));
        for (re, im, zeta) in rows {
            let fhz = im.abs() / (2.0 * std::f64::consts::PI);
            println!("{f},{re:e},{im:e},{fhz:e},{zeta:e}");
        }
    }
    Ok(())
}
