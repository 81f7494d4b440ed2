//! Output layer: run folders, CSV time histories, JSON summaries, plots, progress.
//!
//! Every subcommand that produces results writes them through this module, so that all
//! output folders look alike and no half-written file is ever presented as complete:
//!
//! - [`RunDir`]: one output folder per run. Files are written under temporary names
//!   (`.partial-NAME`) and renamed when complete. From creation until [`RunDir::finish`] the
//!   folder holds an `INCOMPLETE` marker; `finish` replaces it by `manifest.json` listing every
//!   file. A run that fails ([`RunDir::fail`], or a `RunDir` dropped without finishing) keeps
//!   the files completed so far and leaves `INCOMPLETE` naming the failure.
//! - [`TimeHistory`]: named columns with units, rows appended in SI and written as CSV with a
//!   header `name [unit]`, converted to the display unit of each column.
//! - [`Summary`]: a pretty-printed JSON object for scalar results, naming the unit system.
//! - [`Figure`]: one or more vertically stacked [`Panel`]s with line series, a legend,
//!   vertical [`Marker`]s and shaded [`Span`]s (track sections), rendered to PNG and SVG from
//!   the same description with an embedded font (no fontconfig needed).
//! - [`TableFormats`]: tables as CSV and/or Apache Parquet ([`parquet`]: typed columns, the
//!   unit in each column's metadata), chosen per folder with [`RunDir::set_formats`].
//! - [`Progress`]: a progress bar on stderr for long runs, or a line every 10 % when stderr is
//!   not a terminal or `CI` is set.
//!
//! A typical run:
//!
//! ```no_run
//! use dycurv::output::{Column, Figure, Panel, RunDir, Summary, TimeHistory};
//! # fn main() -> Result<(), dycurv::output::OutputError> {
//! let mut dir = RunDir::create("out/example", "dycurv run example.ron")?;
//! let mut th = TimeHistory::new(vec![
//!     Column::new("t", "s"),
//!     Column::scaled("y_w1", "mm", 1e-3), // stored in m, written in mm
//! ])?;
//! th.push_row(&[0.0, 0.0])?;
//! th.push_row(&[0.1, 0.002])?;
//! dir.write_csv("time-history.csv", "wheelset lateral displacement", &th)?;
//! let mut s = Summary::new("si");
//! s.set_value("max_y_w1", 2.0, "mm")?;
//! dir.write_json("summary.json", "peak values", &s)?;
//! let fig = Figure::new("Curve entry").panel(
//!     Panel::new("Leading wheelset", "time [s]", "lateral displacement [mm]")
//!         .series("y_w1", th.display_xy("t", "y_w1")?)
//!         .span(0.0, 0.05, "tangent"),
//! );
//! dir.write_figure("lateral", "lateral displacement", &fig)?;
//! dir.finish()?;
//! # Ok(()) }
//! ```

mod history;
pub mod parquet;
mod plot;
mod progress;
mod run_dir;
mod summary;
mod tables;

use std::path::PathBuf;

pub use history::{Column, TimeHistory};
pub(crate) use plot::{register_font, FAMILY};
pub use plot::{Figure, Marker, Panel, Rgb, Series, Span};
pub use progress::{Progress, ProgressMode};
pub use run_dir::{FileJob, FileRecord, FileWriter, RunDir, INCOMPLETE_MARKER, MANIFEST};
pub use summary::{write_json_pretty, Summary};
pub use tables::{figure_jobs, parquet_name, TableFormats};

/// Errors of the output layer.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// The operating system refused a file operation.
    #[error("cannot {action} {}: {source}", path.display())]
    Io {
        /// What was being done (e.g. `"write"`, `"create folder"`, `"rename"`).
        action: &'static str,
        /// The file or folder.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },

    /// The output folder exists, is not empty and is not a dycurv output folder; dycurv
    /// refuses to mix its results with other files.
    #[error(
        "output folder {} is not empty and holds no dycurv manifest.json or INCOMPLETE marker; \
         choose an empty or new folder",
        .0.display()
    )]
    ForeignDirectory(PathBuf),

    /// A file name given to [`RunDir`] is unusable (absolute, `..`, reserved, duplicate).
    #[error("invalid output file name {name:?}: {reason}")]
    BadFileName {
        /// The name given.
        name: String,
        /// Why it cannot be used.
        reason: &'static str,
    },

    /// Data handed to the output layer are inconsistent (wrong row length, NaN, unknown
    /// column, duplicate column...).
    #[error("{0}")]
    Data(String),

    /// The CSV writer failed.
    #[error("cannot write CSV {}: {source}", path.display())]
    Csv {
        /// The file.
        path: PathBuf,
        /// The CSV crate's error.
        #[source]
        source: csv::Error,
    },

    /// JSON serialization failed.
    #[error("cannot serialize JSON for {}: {source}", path.display())]
    Json {
        /// The file.
        path: PathBuf,
        /// serde_json's error.
        #[source]
        source: serde_json::Error,
    },

    /// The plotting backend failed.
    #[error("cannot draw figure {}: {message}", path.display())]
    Plot {
        /// The image file.
        path: PathBuf,
        /// The backend's message.
        message: String,
    },
}

impl OutputError {
    /// Exit code: 2 (bad input) when the output folder is unusable (permissions, a foreign
    /// folder, a full disk), 1 (internal error) otherwise.
    pub fn exit_code(&self) -> i32 {
        match self {
            OutputError::Io { .. } | OutputError::ForeignDirectory(_) => {
                crate::error::EXIT_BAD_INPUT
            }
            _ => crate::error::EXIT_INTERNAL,
        }
    }

    pub(crate) fn io(
        action: &'static str,
        path: impl Into<PathBuf>,
        source: std::io::Error,
    ) -> Self {
        OutputError::Io {
            action,
            path: path.into(),
            source,
        }
    }
}

/// Formats a number for a result file: rounded to 10 significant digits, then printed in the
/// shortest form that reads back as that rounded value (plain decimal for 1e-4 ≤ |v| < 1e15,
/// exponent form otherwise). The rounding removes the last-digit noise of unit conversion
/// (e.g. `1.0999999999999999` from mm → m → mm); 10 digits are far beyond the accuracy of
/// any result.
pub(crate) fn format_number(v: f64) -> String {
    let mut s = String::with_capacity(24);
    push_number(&mut s, v);
    s
}

/// [`format_number`] appended to `out`, without a temporary string. The shortest digits of
/// `v` (`{:e}`, fast) are rounded to 10 significant digits as decimal text: the interval of
/// reals that read back as `v` is about 1e-16 of `v` wide, 10-digit rounding boundaries are
/// 1e-9 of it apart, so the shortest digits lie on the same side of the boundary as `v`
/// itself, except when they are the boundary (11 digits ending in 5), where `v` is rounded
/// exactly (`{:.9e}`) instead. The 10 digits are then laid out as the shortest form of the
/// rounded value prints (the shortest digits that read back as the double nearest a 10-digit
/// decimal are that decimal's own, trailing zeros dropped).
pub(crate) fn push_number(out: &mut String, v: f64) {
    use std::fmt::Write;
    if v == 0.0 || !v.is_finite() {
        // a zero of either sign is "0"; a value that is not finite never reaches a result
        // file (the tables refuse it), but is printed as Rust prints it
        if v == 0.0 {
            out.push('0');
        } else {
            let _ = write!(out, "{v}");
        }
        return;
    }
    let mut buf = StackStr::<40>::new();
    let _ = write!(buf, "{:e}", v.abs());
    let (mut digits, mut exp) = digits_of(buf.as_bytes());
    if digits.len > 10 {
        let tail = &digits.bytes[10..digits.len];
        if tail == b"5" {
            // exactly between two 10-digit values in its shortest form: round exactly
            let mut exact = StackStr::<40>::new();
            let _ = write!(exact, "{:.9e}", v.abs());
            (digits, exp) = digits_of(exact.as_bytes());
        } else {
            let up = tail[0] >= b'5';
            digits.len = 10;
            if up {
                let mut k = 10;
                loop {
                    if k == 0 {
                        // 9.99...9 rounded up: 1 and one more in the exponent
                        digits.bytes[0] = b'1';
                        digits.len = 1;
                        exp += 1;
                        break;
                    }
                    k -= 1;
                    if digits.bytes[k] == b'9' {
                        digits.bytes[k] = b'0';
                    } else {
                        digits.bytes[k] += 1;
                        break;
                    }
                }
            }
        }
    }
    while digits.len > 1 && digits.bytes[digits.len - 1] == b'0' {
        digits.len -= 1;
    }
    let d = &digits.bytes[..digits.len];
    let push = |out: &mut String, b: &[u8]| out.extend(b.iter().map(|&c| c as char));
    if v < 0.0 {
        out.push('-');
    }
    if (-4..15).contains(&exp) {
        let n = d.len() as i32;
        if exp < 0 {
            out.push_str("0.");
            for _ in 0..(-exp - 1) {
                out.push('0');
            }
            push(out, d);
        } else if n > exp + 1 {
            let split = (exp + 1) as usize;
            push(out, &d[..split]);
            out.push('.');
            push(out, &d[split..]);
        } else {
            push(out, d);
            for _ in 0..(exp + 1 - n) {
                out.push('0');
            }
        }
    } else {
        push(out, &d[..1]);
        if d.len() > 1 {
            out.push('.');
            push(out, &d[1..]);
        }
        let _ = write!(out, "e{exp}");
    }
}

/// The significant digits and the decimal exponent of a number printed as `D.DDDDeX`.
fn digits_of(text: &[u8]) -> (StackStr<40>, i32) {
    let mut digits = StackStr::<40>::new();
    let mut exp = 0_i32;
    let mut k = 0;
    while k < text.len() {
        let c = text[k];
        if c == b'e' {
            let (neg, rest) = match text.get(k + 1) {
                Some(b'-') => (true, &text[k + 2..]),
                _ => (false, &text[k + 1..]),
            };
            for &e in rest {
                exp = exp * 10 + i32::from(e - b'0');
            }
            if neg {
                exp = -exp;
            }
            break;
        }
        if c.is_ascii_digit() {
            digits.push_byte(c);
        }
        k += 1;
    }
    (digits, exp)
}

/// A fixed-capacity ASCII string on the stack, for formatting a number without allocating.
struct StackStr<const N: usize> {
    bytes: [u8; N],
    len: usize,
}

impl<const N: usize> StackStr<N> {
    fn new() -> Self {
        StackStr {
            bytes: [0; N],
            len: 0,
        }
    }
    fn push_byte(&mut self, b: u8) {
        if self.len < N {
            self.bytes[self.len] = b;
            self.len += 1;
        }
    }
    fn as_bytes(&self) -> &[u8] {
        &self.bytes[..self.len]
    }
}

impl<const N: usize> std::fmt::Write for StackStr<N> {
    fn write_str(&mut self, s: &str) -> std::fmt::Result {
        if self.len + s.len() > N {
            return Err(std::fmt::Error);
        }
        self.bytes[self.len..self.len + s.len()].copy_from_slice(s.as_bytes());
        self.len += s.len();
        Ok(())
    }
}

/// The formatting [`format_number`] had before [`push_number`]: format, read back, format
/// again; kept for the test that the two agree.
#[cfg(test)]
fn format_number_reference(v: f64) -> String {
    if v == 0.0 {
        return "0".to_string();
    }
    let rounded: f64 = format!("{v:.9e}").parse().unwrap_or(v);
    let a = rounded.abs();
    if (1e-4..1e15).contains(&a) {
        format!("{rounded}")
    } else {
        format!("{rounded:e}")
    }
}

#[cfg(test)]
mod tests {
    use super::{format_number, format_number_reference};

    #[test]
    fn numbers_round_trip_at_ten_digits() {
        assert_eq!(format_number(0.0), "0");
        assert_eq!(format_number(1.1 * 0.0254 / 0.0254), "1.1");
        assert_eq!(format_number(-2.5e-7), "-2.5e-7");
        assert_eq!(format_number(1.0e7), "10000000");
        assert_eq!(format_number(std::f64::consts::PI), "3.141592654");
        for v in [1.234_567_89e-12, 9.87e20, -0.5, 123_456.789] {
            let back: f64 = format_number(v).parse().unwrap();
            assert!(((back - v) / v).abs() < 1e-9, "{v}");
        }
    }

    /// The one-pass layout prints what formatting, reading back and formatting again printed,
    /// over values of every magnitude and sign, the range limits and roundings that carry
    /// into a new digit (9.9999999996 -> 10).
    #[test]
    fn one_pass_layout_equals_the_reference() {
        let mut values = vec![
            1e-4,
            9.9999999996e-5,
            1e15,
            9.99999999996e14,
            0.1,
            1.0,
            10.0,
            9.9999999996,
            123_456_789_012.0,
            1.5e-300,
            4.9e-324,
            1.5e308,
            -f64::MIN_POSITIVE,
            0.3048,
            25.4,
            1.0 / 3.0,
            -2.0 / 3.0,
            100.0,
            1e7,
            12_345.678_9,
        ];
        let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
        for _ in 0..20_000 {
            // a xorshift walk over the bit patterns of finite doubles
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let v = f64::from_bits(x);
            if v.is_finite() {
                values.push(v);
            }
            let e = ((x >> 11) % 40) as i32 - 20;
            values.push(((x % 2_000_001) as f64 - 1e6) * 10f64.powi(e));
        }
        for v in values {
            assert_eq!(format_number(v), format_number_reference(v), "{v:e}");
        }
        // where rounding to 10 digits passes the largest double, the old way read the rounded
        // text back as infinity and printed `inf`; the one-pass layout prints the digits
        assert_eq!(format_number_reference(f64::MAX), "inf");
        assert_eq!(format_number(f64::MAX), "1.797693135e308");
    }
}
