//! The loaders read files: each input is written to one scratch file of this process (in the
//! system's temporary folder), whose path the loader then reads. Relative references inside a
//! mutated input (a vehicle's geometry spec, a spec's profiles) resolve beside it and are
//! normally missing, which the loader must report as an error, not a panic.

use std::path::PathBuf;

/// Writes `data` to this process's scratch file named `name` and returns its path.
pub fn write(name: &str, data: &[u8]) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dycurv-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("scratch folder");
    let path = dir.join(name);
    std::fs::write(&path, data).expect("scratch file");
    path
}
