//! Reading input text files: UTF-8 is required, and a file that is not UTF-8 is refused with
//! the line and column of its first invalid byte (so that a stray Latin-1 degree sign in a
//! comment can be found), as an [`std::io::Error`] of kind `InvalidData`, which every loader
//! already reports with the file's name.

use std::path::Path;

/// The whole of file `path` as text. A file that is not valid UTF-8 gives an `InvalidData`
/// error saying where: `invalid UTF-8 at line L, column C (byte B)`, the column counted in
/// characters from 1.
pub fn read_to_string(path: &Path) -> std::io::Result<String> {
    let bytes = std::fs::read(path)?;
    from_utf8(bytes)
}

/// [`read_to_string`] on bytes already read.
pub fn from_utf8(bytes: Vec<u8>) -> std::io::Result<String> {
    String::from_utf8(bytes).map_err(|e| {
        let good = e.utf8_error().valid_up_to();
        let (line, column) = line_column(&e.as_bytes()[..good]);
        std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!(
                "invalid UTF-8 at line {line}, column {column} (byte {}): input files must be \
                 UTF-8 text",
                good + 1
            ),
        )
    })
}

/// Line and column (both from 1, the column in characters) of the position just after the
/// valid UTF-8 text `before`.
fn line_column(before: &[u8]) -> (usize, usize) {
    // `before` is valid UTF-8 by construction
    let text = std::str::from_utf8(before).unwrap_or_default();
    let line = text.matches('\n').count() + 1;
    let last = text.rsplit('\n').next().unwrap_or_default();
    (line, last.chars().count() + 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn invalid_utf8_is_located() {
        let e = from_utf8(b"ab\nc\xc3\xa9d\n  \xb0x".to_vec()).unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::InvalidData);
        // line 3, after two spaces: column 3; byte 11 counted from 1
        assert!(e.to_string().contains("line 3, column 3 (byte 11)"), "{e}");
        let e = from_utf8(b"\xff".to_vec()).unwrap_err();
        assert!(e.to_string().contains("line 1, column 1 (byte 1)"), "{e}");
        assert_eq!(from_utf8(b"ok\n".to_vec()).unwrap(), "ok\n");
    }
}
