//! Re-opening a finished folder to add or replace files (a batch plan's folder gains its
//! merged tables and its Slurm scripts), keeping what it already holds.

use std::fs;
use std::path::PathBuf;
use std::time::SystemTime;

use super::{Manifest, RunDir, State, FILE_LINE, INCOMPLETE_MARKER, MANIFEST};
use crate::output::OutputError;

impl RunDir {
    /// Re-opens the dycurv folder `root` for `command`: its files (as its `manifest.json`, or
    /// its `INCOMPLETE` marker, lists them) and metadata are kept and listed again, except
    /// those named in `replacing`, which are removed and may be written anew. Until
    /// [`RunDir::finish`] the folder holds an `INCOMPLETE` marker again, as a new one does.
    /// A folder that is not a dycurv folder is refused ([`OutputError::ForeignDirectory`]).
    pub fn reopen(
        root: impl Into<PathBuf>,
        command: impl Into<String>,
        replacing: &[&str],
    ) -> Result<RunDir, OutputError> {
        let root = root.into();
        let manifest_path = root.join(MANIFEST);
        let marker_path = root.join(INCOMPLETE_MARKER);
        let (mut files, metadata) = if let Ok(text) = fs::read_to_string(&manifest_path) {
            let m: Manifest = serde_json::from_str(&text).map_err(|source| OutputError::Json {
                path: manifest_path.clone(),
                source,
            })?;
            (m.files, m.metadata)
        } else if let Ok(text) = fs::read_to_string(&marker_path) {
            let files = text
                .lines()
                .filter_map(|l| l.strip_prefix(FILE_LINE))
                .map(|name| super::FileRecord {
                    name: name.to_string(),
                    description: "(listed by an earlier step that did not finish)".into(),
                    bytes: fs::metadata(root.join(name)).map_or(0, |m| m.len()),
                })
                .collect();
            (files, serde_json::Map::new())
        } else {
            return Err(OutputError::ForeignDirectory(root));
        };
        files.retain(|f| !replacing.contains(&f.name.as_str()));
        for name in replacing {
            let p = root.join(name);
            if p.is_file() {
                fs::remove_file(&p).map_err(|e| OutputError::io("remove", &p, e))?;
            }
        }
        let started = SystemTime::now();
        let dir = RunDir {
            root,
            command: command.into(),
            started,
            files,
            metadata,
            state: State::Open,
            formats: crate::output::TableFormats::default(),
        };
        dir.write_marker(&format!(
            "This dycurv step has not finished.\nstarted: {}\nprocess: {}\n",
            super::utc_string(started),
            std::process::id()
        ))?;
        if manifest_path.is_file() {
            fs::remove_file(&manifest_path)
                .map_err(|e| OutputError::io("remove", &manifest_path, e))?;
        }
        Ok(dir)
    }
}
