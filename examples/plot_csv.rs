//! Line plots of columns of CSV files in one panel (PNG and SVG), with dycurv's figure style:
//! for showing another program's results beside dycurv's. Each series is
//! `FILE:X_COLUMN:Y_COLUMN:LABEL`, the columns named by their header (the part before ` [`).
//! Used by `benches/dytsi/compare.sh` for the transient's plot.
//!
//! ```sh
//! cargo run --profile test --example plot_csv -- "Title" "time [s]" "y [mm]" out/plot \
//!     transient.csv:t:DYTSI ws3.y:DYTSI transient.csv:t:dycurv ws3.y:dycurv
//! ```

use dycurv::output::{Figure, Panel};
use std::error::Error;
use std::path::Path;

/// The `(x, y)` points of columns `x` and `y` of the CSV file `path`.
fn column_pair(path: &str, x: &str, y: &str) -> Result<Vec<(f64, f64)>, Box<dyn Error>> {
    let mut r = csv::Reader::from_path(path).map_err(|e| format!("{path}: {e}"))?;
    let names: Vec<String> = r
        .headers()?
        .iter()
        .map(|h| h.split(" [").next().unwrap_or(h).to_string())
        .collect();
    let find = |c: &str| {
        names
            .iter()
            .position(|n| n == c)
            .ok_or_else(|| format!("{path}: no column {c:?} (columns: {})", names.join(", ")))
    };
    let (ix, iy) = (find(x)?, find(y)?);
    let mut out = Vec::new();
    for (k, rec) in r.records().enumerate() {
        let rec = rec?;
        let v = |i: usize| -> Result<f64, String> {
            rec.get(i)
                .unwrap_or("")
                .parse::<f64>()
                .map_err(|e| format!("{path}: row {}: {e}", k + 2))
        };
        let (a, b) = (v(ix)?, v(iy)?);
        if a.is_finite() && b.is_finite() {
            out.push((a, b));
        }
    }
    Ok(out)
}

fn main() -> Result<(), Box<dyn Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 5 {
        return Err("usage: plot_csv TITLE X_LABEL Y_LABEL OUT_STEM FILE:X:Y:LABEL...".into());
    }
    let mut panel = Panel::new(args[0].clone(), args[1].clone(), args[2].clone());
    for spec in &args[4..] {
        let parts: Vec<&str> = spec.splitn(4, ':').collect();
        let [file, x, y, label] = parts[..] else {
            return Err(format!("{spec:?}: a series is FILE:X_COLUMN:Y_COLUMN:LABEL").into());
        };
        panel = panel.series(label, column_pair(file, x, y)?);
    }
    let fig = Figure::new(args[0].clone()).panel(panel);
    let stem = Path::new(&args[3]);
    fig.render_png(&stem.with_extension("png"))?;
    fig.render_svg(&stem.with_extension("svg"))?;
    Ok(())
}
