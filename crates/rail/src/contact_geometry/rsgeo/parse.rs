//! Reading the text of an `RSGEO.dat` file into validated columns (the layout and the checks
//! are described in the docs of [`super`]).

use std::path::Path;

use super::{RsgeoError, COLUMNS, FILE_COLUMNS, USED_COLUMNS};

/// Columns that must be positive: N0, a, b, r, C11, C22, q0.
const POSITIVE: [usize; 7] = [1, 3, 4, 6, 7, 8, 11];

/// At most this many characters of offending text are quoted in an error.
const QUOTE: usize = 40;

fn quote(s: &str) -> String {
    if s.chars().count() <= QUOTE {
        s.to_string()
    } else {
        let mut q: String = s.chars().take(QUOTE).collect();
        q.push('…');
        q
    }
}

/// Is `token` a double-quoted name (`"…"`)?
fn is_quoted(token: &str) -> bool {
    token.len() >= 2 && token.starts_with('"') && token.ends_with('"')
}

/// The used columns of the first (only) table in `text`, column-major; `path` names the file
/// in errors.
pub(super) fn parse_columns(
    text: &str,
    path: &Path,
) -> Result<[Vec<f64>; USED_COLUMNS], RsgeoError> {
    let p = || path.to_path_buf();
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    // Non-blank lines with their 1-based numbers; blank lines are skipped everywhere.
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty());

    let Some((mark_line, mark)) = lines.next() else {
        return Err(RsgeoError::Empty { path: p() });
    };
    if !mark.starts_with('#') {
        return Err(RsgeoError::MissingTableMark {
            path: p(),
            line: mark_line,
            found: quote(mark),
        });
    }

    let Some((header_line, header)) = lines.next() else {
        return Err(RsgeoError::MissingHeader {
            path: p(),
            line: mark_line,
            found: "end of file".into(),
        });
    };
    let names: Vec<&str> = header.split_whitespace().collect();
    if header.starts_with('#') || !names.iter().all(|t| is_quoted(t)) {
        return Err(RsgeoError::MissingHeader {
            path: p(),
            line: header_line,
            found: format!("`{}`", quote(header)),
        });
    }
    if names.len() != FILE_COLUMNS {
        return Err(RsgeoError::HeaderColumns {
            path: p(),
            line: header_line,
            found: names.len(),
            expected: FILE_COLUMNS,
        });
    }

    let mut columns: [Vec<f64>; USED_COLUMNS] = Default::default();
    let mut last_line = header_line;
    for (line, row) in lines {
        if row.starts_with('#') {
            return Err(RsgeoError::MultipleTables { path: p(), line });
        }
        let fields: Vec<&str> = row.split_whitespace().collect();
        if fields.len() != FILE_COLUMNS {
            return Err(RsgeoError::FieldCount {
                path: p(),
                line,
                found: fields.len(),
                expected: FILE_COLUMNS,
            });
        }
        let mut values = [0.0; FILE_COLUMNS];
        for (k, (field, slot)) in fields.iter().zip(values.iter_mut()).enumerate() {
            let v: f64 = field.parse().map_err(|_| RsgeoError::NotANumber {
                path: p(),
                line,
                column: COLUMNS[k],
                text: quote(field),
            })?;
            if !v.is_finite() {
                return Err(RsgeoError::NonFinite {
                    path: p(),
                    line,
                    column: COLUMNS[k],
                    text: quote(field),
                });
            }
            *slot = v;
        }
        if let Some(&previous) = columns[0].last() {
            if values[0] <= previous {
                return Err(RsgeoError::NotIncreasing {
                    path: p(),
                    line,
                    column: COLUMNS[0],
                    previous,
                    value: values[0],
                });
            }
        }
        for &k in &POSITIVE {
            if values[k] <= 0.0 {
                return Err(RsgeoError::NotPositive {
                    path: p(),
                    line,
                    column: COLUMNS[k],
                    value: values[k],
                });
            }
        }
        // the 13th column is checked to be a finite number, then dropped
        for (column, v) in columns.iter_mut().zip(values) {
            column.push(v);
        }
        last_line = line;
    }
    if columns[0].len() < 2 {
        return Err(RsgeoError::TooFewRows {
            path: p(),
            line: last_line,
            rows: columns[0].len(),
        });
    }
    Ok(columns)
}
