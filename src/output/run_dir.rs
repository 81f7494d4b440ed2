//! One output folder per run, with atomic file writes, an `INCOMPLETE` marker and a manifest.

use std::fmt::Display;
use std::fs;
use std::io::Write;
use std::path::{Component, Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

use serde::{Deserialize, Serialize};

use super::{Figure, OutputError, TimeHistory};

mod parallel;
mod reopen;

pub use parallel::{FileJob, FileWriter};

/// Name of the manifest written by [`RunDir::finish`]; it exists only in a complete run.
pub const MANIFEST: &str = "manifest.json";
/// Name of the marker present while a run is in progress and left by a failed run.
pub const INCOMPLETE_MARKER: &str = "INCOMPLETE";

/// Prefix of the lines of the `INCOMPLETE` marker that name files completed before the
/// failure (the marker is meant for people, but these lines are also read back by
/// [`RunDir::create`] to clean up a previous failed run).
const FILE_LINE: &str = "file: ";

/// One file of a run, as listed in `manifest.json`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct FileRecord {
    /// Path relative to the run folder, with `/` separators.
    pub name: String,
    /// What the file holds, in a sentence.
    pub description: String,
    /// Size in bytes.
    pub bytes: u64,
}

/// The content of `manifest.json`.
#[derive(Debug, Serialize, Deserialize)]
struct Manifest {
    program: String,
    version: String,
    command: String,
    status: String,
    started_utc: String,
    finished_utc: String,
    elapsed_s: f64,
    #[serde(default)]
    metadata: serde_json::Map<String, serde_json::Value>,
    files: Vec<FileRecord>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum State {
    Open,
    Closed,
}

/// An output folder for one run.
///
/// - [`RunDir::create`] makes the folder (and its parents) and writes an `INCOMPLETE` marker
///   at once, so that a run killed at any moment is recognisable.
/// - Each `write_*` method writes to `.partial-NAME` in the same folder and renames it to
///   `NAME` only when complete (rename within one folder is atomic on POSIX file systems), then
///   records it.
/// - [`RunDir::finish`] writes `manifest.json` (program, version, command, times, metadata,
///   files with sizes) and removes `INCOMPLETE`.
/// - [`RunDir::fail`] (or dropping the `RunDir` without finishing) rewrites `INCOMPLETE` with
///   the reason and the list of files completed before the failure, which are kept (for a
///   solver failure they hold the results up to the failure).
///
/// Re-using a folder: a folder holding a previous dycurv run (a `manifest.json` or an
/// `INCOMPLETE` marker) is cleaned of the files that run listed, of leftover `.partial-*`
/// files and of its markers; other files are left alone and not listed. A non-empty folder
/// without either is refused ([`OutputError::ForeignDirectory`]).
#[derive(Debug)]
pub struct RunDir {
    root: PathBuf,
    command: String,
    started: SystemTime,
    files: Vec<FileRecord>,
    metadata: serde_json::Map<String, serde_json::Value>,
    state: State,
    formats: super::TableFormats,
}

impl RunDir {
    /// Creates (or re-uses, see the type docs) the folder `root` for a run of `command` (the
    /// command line as the user typed it, recorded in the manifest).
    pub fn create(
        root: impl Into<PathBuf>,
        command: impl Into<String>,
    ) -> Result<RunDir, OutputError> {
        let root = root.into();
        let command = command.into();
        if root.exists() && !root.is_dir() {
            return Err(OutputError::io(
                "use as output folder",
                &root,
                std::io::Error::new(std::io::ErrorKind::AlreadyExists, "it is a file"),
            ));
        }
        fs::create_dir_all(&root).map_err(|e| OutputError::io("create folder", &root, e))?;
        clean_previous_run(&root)?;
        let started = SystemTime::now();
        let dir = RunDir {
            root,
            command,
            started,
            files: Vec::new(),
            metadata: serde_json::Map::new(),
            state: State::Open,
            formats: super::TableFormats::default(),
        };
        dir.write_running_marker()?;
        Ok(dir)
    }

    /// The marker of a run in progress: when and by which process it started and every file
    /// finished so far (rewritten as each is finished, so that a run killed at any moment
    /// leaves the list of its files for the next run into the folder to remove).
    fn write_running_marker(&self) -> Result<PathBuf, OutputError> {
        let mut text = format!(
            "This dycurv run has not finished.\n\
             command: {}\n\
             started: {}\n\
             process: {}\n\
             If no such dycurv process is running, the run was interrupted.\n",
            self.command,
            utc_string(self.started),
            std::process::id()
        );
        if self.files.is_empty() {
            return self.write_marker(&text);
        }
        text.push_str("Files finished so far (each is whole):\n");
        for f in &self.files {
            text.push_str(FILE_LINE);
            text.push_str(&f.name);
            text.push('\n');
        }
        // each file itself is synced when written; the list is replaced atomically without a
        // sync of its own (it is rewritten after every file: a batch of thousands of cases
        // would pay one more sync per file for a list that only a power cut could lose)
        let path = self.root.join(INCOMPLETE_MARKER);
        let tmp = self.root.join(partial_name(INCOMPLETE_MARKER));
        fs::write(&tmp, text.as_bytes()).map_err(|e| OutputError::io("write", &tmp, e))?;
        fs::rename(&tmp, &path).map_err(|e| OutputError::io("rename", &tmp, e))?;
        Ok(path)
    }

    /// The run folder.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// The files completed so far, in order of writing.
    pub fn files(&self) -> &[FileRecord] {
        &self.files
    }

    /// Chooses the formats the folder's tables are written in ([`RunDir::write_csv`],
    /// [`RunDir::write_table`]); CSV only until set.
    pub fn set_formats(&mut self, formats: super::TableFormats) {
        self.formats = formats;
    }

    /// The formats the folder's tables are written in.
    pub fn formats(&self) -> super::TableFormats {
        self.formats
    }

    /// Adds a metadata entry to the manifest (e.g. `"units"`, `"model"`, `"solver"`).
    pub fn set_metadata(&mut self, key: &str, value: impl Into<serde_json::Value>) {
        self.metadata.insert(key.to_string(), value.into());
    }

    /// Writes file `name` (relative to the run folder; `/` separates sub-folders, which are
    /// created) through `write`, which receives the temporary path to write to. The file
    /// appears under `name` only if `write` succeeds; on failure the partial file is removed.
    pub fn write_with<F>(
        &mut self,
        name: &str,
        description: &str,
        write: F,
    ) -> Result<PathBuf, OutputError>
    where
        F: FnOnce(&Path) -> Result<(), OutputError>,
    {
        self.check_open()?;
        let rel = self.check_name(name)?;
        let target = self.root.join(&rel);
        let parent = target.parent().unwrap_or(&self.root).to_path_buf();
        fs::create_dir_all(&parent).map_err(|e| OutputError::io("create folder", &parent, e))?;
        let file_name = target
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let tmp = parent.join(partial_name(&file_name));
        if let Err(e) = write(&tmp) {
            let _ = fs::remove_file(&tmp);
            return Err(e);
        }
        let bytes = fs::metadata(&tmp)
            .map_err(|e| OutputError::io("inspect", &tmp, e))?
            .len();
        fs::rename(&tmp, &target).map_err(|e| OutputError::io("rename", &tmp, e))?;
        self.files.push(FileRecord {
            name: name.to_string(),
            description: description.to_string(),
            bytes,
        });
        self.write_running_marker()?;
        Ok(target)
    }

    /// Writes `bytes` to file `name`.
    pub fn write_bytes(
        &mut self,
        name: &str,
        description: &str,
        bytes: &[u8],
    ) -> Result<PathBuf, OutputError> {
        self.write_with(name, description, |p| write_file(p, bytes))
    }

    /// Writes a time history as CSV to file `name`, and/or as Parquet to its `.parquet` twin,
    /// as the folder's formats ask ([`RunDir::set_formats`]); returns the first file's path.
    pub fn write_csv(
        &mut self,
        name: &str,
        description: &str,
        history: &TimeHistory,
    ) -> Result<PathBuf, OutputError> {
        self.write_history(name, description, history)
    }

    /// Writes `value` as pretty-printed JSON (with a final newline) to file `name`.
    pub fn write_json<T: Serialize + ?Sized>(
        &mut self,
        name: &str,
        description: &str,
        value: &T,
    ) -> Result<PathBuf, OutputError> {
        self.write_with(name, description, |p| super::write_json_pretty(p, value))
    }

    /// Renders `figure` to `STEM.png` and `STEM.svg` (both listed) and returns their paths.
    pub fn write_figure(
        &mut self,
        stem: &str,
        description: &str,
        figure: &Figure,
    ) -> Result<(PathBuf, PathBuf), OutputError> {
        let png = self.write_with(&format!("{stem}.png"), description, |p| {
            figure.render_png(p)
        })?;
        let svg = self.write_with(&format!("{stem}.svg"), description, |p| {
            figure.render_svg(p)
        })?;
        Ok((png, svg))
    }

    /// Completes the run: writes `manifest.json` and removes the `INCOMPLETE` marker.
    /// Returns the manifest's path.
    pub fn finish(mut self) -> Result<PathBuf, OutputError> {
        self.check_open()?;
        let finished = SystemTime::now();
        let manifest = Manifest {
            program: "dycurv".to_string(),
            version: env!("CARGO_PKG_VERSION").to_string(),
            command: self.command.clone(),
            status: "complete".to_string(),
            started_utc: utc_string(self.started),
            finished_utc: utc_string(finished),
            elapsed_s: finished
                .duration_since(self.started)
                .map(|d| d.as_secs_f64())
                .unwrap_or(0.0),
            metadata: self.metadata.clone(),
            files: self.files.clone(),
        };
        let path = self.root.join(MANIFEST);
        let tmp = self.root.join(partial_name(MANIFEST));
        super::write_json_pretty(&tmp, &manifest)?;
        fs::rename(&tmp, &path).map_err(|e| OutputError::io("rename", &tmp, e))?;
        let marker = self.root.join(INCOMPLETE_MARKER);
        fs::remove_file(&marker).map_err(|e| OutputError::io("remove", &marker, e))?;
        self.state = State::Closed;
        Ok(path)
    }

    /// Marks the run as failed with `reason`: `INCOMPLETE` names the failure and lists the
    /// files completed before it (kept; for a solver failure they hold results up to the
    /// failure). No manifest is written. Returns the marker's path.
    pub fn fail(mut self, reason: &dyn Display) -> Result<PathBuf, OutputError> {
        self.state = State::Closed;
        self.write_failure(&reason.to_string())
    }

    fn write_failure(&self, reason: &str) -> Result<PathBuf, OutputError> {
        let mut text = format!(
            "This dycurv run FAILED and is incomplete.\n\
             command: {}\n\
             started: {}\n\
             stopped: {}\n\
             reason: {}\n",
            self.command,
            utc_string(self.started),
            utc_string(SystemTime::now()),
            reason.replace('\n', "\n        ")
        );
        if self.files.is_empty() {
            text.push_str("No result file was completed.\n");
        } else {
            text.push_str(
                "Files completed before the failure (each is whole; together they cover the run \
                 only up to the failure):\n",
            );
            for f in &self.files {
                text.push_str(FILE_LINE);
                text.push_str(&f.name);
                text.push('\n');
            }
        }
        self.write_marker(&text)
    }

    fn write_marker(&self, text: &str) -> Result<PathBuf, OutputError> {
        let path = self.root.join(INCOMPLETE_MARKER);
        let tmp = self.root.join(partial_name(INCOMPLETE_MARKER));
        write_file(&tmp, text.as_bytes())?;
        fs::rename(&tmp, &path).map_err(|e| OutputError::io("rename", &tmp, e))?;
        Ok(path)
    }

    fn check_open(&self) -> Result<(), OutputError> {
        match self.state {
            State::Open => Ok(()),
            State::Closed => Err(OutputError::Data(format!(
                "run folder {} is already finished or failed",
                self.root.display()
            ))),
        }
    }

    fn check_name(&self, name: &str) -> Result<PathBuf, OutputError> {
        let bad = |reason| OutputError::BadFileName {
            name: name.to_string(),
            reason,
        };
        if name.is_empty() {
            return Err(bad("empty"));
        }
        let rel = PathBuf::from(name);
        let mut parts = 0;
        for c in rel.components() {
            match c {
                Component::Normal(s) => {
                    if s.to_string_lossy().starts_with('.') {
                        return Err(bad(
                            "names starting with '.' are reserved for partial files",
                        ));
                    }
                    parts += 1;
                }
                _ => return Err(bad("must be a relative path without '.' or '..'")),
            }
        }
        if parts == 0 {
            return Err(bad("empty"));
        }
        if name == MANIFEST || name == INCOMPLETE_MARKER {
            return Err(bad("reserved for the run folder's own marker files"));
        }
        if self.files.iter().any(|f| f.name == name) {
            return Err(bad("already written in this run"));
        }
        Ok(rel)
    }
}

impl Drop for RunDir {
    /// A `RunDir` dropped while open (early return through `?`, a panic) records that the run
    /// ended without finishing.
    fn drop(&mut self) {
        if self.state == State::Open {
            self.state = State::Closed;
            let _ = self.write_failure(
                "the run ended without finishing (an error was returned before the results \
                 were complete, or the program panicked)",
            );
        }
    }
}

/// Prefix of the temporary name a file has while it is being written.
const PARTIAL_PREFIX: &str = ".partial-";

/// Temporary name of `file_name` while it is written: `.partial-NAME`, which keeps the
/// extension (the PNG encoder picks its format from it) and is hidden in listings.
fn partial_name(file_name: &str) -> String {
    format!("{PARTIAL_PREFIX}{file_name}")
}

fn write_file(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    let mut f = fs::File::create(path).map_err(|e| OutputError::io("create", path, e))?;
    f.write_all(bytes)
        .map_err(|e| OutputError::io("write", path, e))?;
    f.sync_all().map_err(|e| OutputError::io("sync", path, e))?;
    Ok(())
}

/// Removes what a previous dycurv run left in `root` (see [`RunDir`]); refuses a foreign,
/// non-empty folder.
fn clean_previous_run(root: &Path) -> Result<(), OutputError> {
    let entries: Vec<_> = fs::read_dir(root)
        .map_err(|e| OutputError::io("list", root, e))?
        .filter_map(Result::ok)
        .collect();
    if entries.is_empty() {
        return Ok(());
    }
    // a run killed while it wrote its first marker leaves nothing but that marker's temporary
    // file: the folder is a dycurv run's, never finished
    let first_marker = partial_name(INCOMPLETE_MARKER);
    if entries
        .iter()
        .all(|e| e.file_name() == first_marker.as_str())
    {
        for e in &entries {
            fs::remove_file(e.path()).map_err(|err| OutputError::io("remove", e.path(), err))?;
        }
        return Ok(());
    }
    let manifest = root.join(MANIFEST);
    let marker = root.join(INCOMPLETE_MARKER);
    if !manifest.is_file() && !marker.is_file() {
        return Err(OutputError::ForeignDirectory(root.to_path_buf()));
    }
    let mut old: Vec<String> = Vec::new();
    if let Ok(text) = fs::read_to_string(&manifest) {
        if let Ok(m) = serde_json::from_str::<Manifest>(&text) {
            old.extend(m.files.into_iter().map(|f| f.name));
        }
    }
    if let Ok(text) = fs::read_to_string(&marker) {
        old.extend(
            text.lines()
                .filter_map(|l| l.strip_prefix(FILE_LINE))
                .map(str::to_string),
        );
    }
    for name in old {
        // Only plain relative names are ever written by RunDir; ignore anything else.
        let rel = PathBuf::from(&name);
        if rel.components().all(|c| matches!(c, Component::Normal(_))) {
            let p = root.join(rel);
            if p.is_file() {
                fs::remove_file(&p).map_err(|e| OutputError::io("remove", &p, e))?;
            }
        }
    }
    remove_partials(root)?;
    // the runs an earlier run made in sub-folders (a batch's `cases/<case>/`), each a dycurv
    // run folder of its own: cleaned the same way and removed when nothing else is left in
    // them, as is a folder between (`cases/`) that they leave empty
    remove_sub_runs(root, 0)?;
    for p in [manifest, marker] {
        if p.is_file() {
            fs::remove_file(&p).map_err(|e| OutputError::io("remove", &p, e))?;
        }
    }
    Ok(())
}

/// How deep below a run folder [`remove_sub_runs`] looks for the runs of an earlier run
/// (`cases/<case>/` is depth 2).
const SUB_RUN_DEPTH: usize = 3;

/// Whether `dir` is a dycurv run folder (holds a manifest or an `INCOMPLETE` marker).
fn is_run_folder(dir: &Path) -> bool {
    dir.join(MANIFEST).is_file() || dir.join(INCOMPLETE_MARKER).is_file()
}

/// Cleans every dycurv run folder below `dir` (down to [`SUB_RUN_DEPTH`]) as
/// [`clean_previous_run`] does and removes the folders that this leaves empty; files and
/// folders no dycurv run listed are kept (an empty folder of the user's too). Returns whether
/// it found a run.
fn remove_sub_runs(dir: &Path, depth: usize) -> Result<bool, OutputError> {
    if depth >= SUB_RUN_DEPTH {
        return Ok(false);
    }
    let mut found = false;
    for entry in fs::read_dir(dir).map_err(|e| OutputError::io("list", dir, e))? {
        let entry = entry.map_err(|e| OutputError::io("list", dir, e))?;
        let p = entry.path();
        // a symbolic link is never followed: what it points to is not the run's
        let is_dir = entry.file_type().map(|t| t.is_dir()).unwrap_or(false);
        if !is_dir {
            continue;
        }
        let here = if is_run_folder(&p) {
            clean_previous_run(&p)?;
            true
        } else {
            remove_sub_runs(&p, depth + 1)?
        };
        if here {
            found = true;
            let empty = fs::read_dir(&p)
                .map(|mut d| d.next().is_none())
                .unwrap_or(false);
            if empty {
                fs::remove_dir(&p).map_err(|e| OutputError::io("remove", &p, e))?;
            }
        }
    }
    Ok(found)
}

fn remove_partials(dir: &Path) -> Result<(), OutputError> {
    for entry in fs::read_dir(dir).map_err(|e| OutputError::io("list", dir, e))? {
        let entry = entry.map_err(|e| OutputError::io("list", dir, e))?;
        let p = entry.path();
        let name = entry.file_name().to_string_lossy().into_owned();
        if p.is_dir() {
            remove_partials(&p)?;
        } else if name.starts_with(PARTIAL_PREFIX) {
            fs::remove_file(&p).map_err(|e| OutputError::io("remove", &p, e))?;
        }
    }
    Ok(())
}

/// `YYYY-MM-DDTHH:MM:SSZ` for a system time (UTC; proleptic Gregorian calendar, civil-from-days
/// algorithm of H. Hinnant).
fn utc_string(t: SystemTime) -> String {
    let secs = t
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_secs() as i64)
        .unwrap_or(0);
    let days = secs.div_euclid(86_400);
    let rem = secs.rem_euclid(86_400);
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        (rem / 60) % 60,
        rem % 60
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::Column;
    use std::time::Duration;

    fn scratch(name: &str) -> PathBuf {
        let p = std::env::temp_dir().join(format!("dycurv-rundir-{}-{name}", std::process::id()));
        let _ = fs::remove_dir_all(&p);
        p
    }

    #[test]
    fn utc_dates_match_known_instants() {
        assert_eq!(utc_string(UNIX_EPOCH), "1970-01-01T00:00:00Z");
        // 2000-02-29T12:34:56Z = 951827696 s (leap day of a century leap year).
        let t = UNIX_EPOCH + Duration::from_secs(951_827_696);
        assert_eq!(utc_string(t), "2000-02-29T12:34:56Z");
        let t = UNIX_EPOCH + Duration::from_secs(4_102_444_799);
        assert_eq!(utc_string(t), "2099-12-31T23:59:59Z");
    }

    #[test]
    fn finished_run_has_manifest_and_no_marker() {
        let root = scratch("ok");
        let mut dir = RunDir::create(&root, "dycurv test").unwrap();
        assert!(
            root.join(INCOMPLETE_MARKER).is_file(),
            "marker present while running"
        );
        dir.write_bytes("a.txt", "a file", b"hello").unwrap();
        dir.write_bytes("sub/b.txt", "another", b"xy").unwrap();
        dir.set_metadata("units", "si");
        let manifest = dir.finish().unwrap();
        assert!(!root.join(INCOMPLETE_MARKER).exists());
        let m: serde_json::Value =
            serde_json::from_str(&fs::read_to_string(manifest).unwrap()).unwrap();
        assert_eq!(m["status"], "complete");
        assert_eq!(m["metadata"]["units"], "si");
        assert_eq!(m["files"][0]["name"], "a.txt");
        assert_eq!(m["files"][0]["bytes"], 5);
        assert_eq!(m["files"][1]["name"], "sub/b.txt");
        // No partial file is left behind.
        let names: Vec<_> = fs::read_dir(&root)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert!(names.iter().all(|n| !n.contains("partial")), "{names:?}");
        fs::remove_dir_all(&root).unwrap();
    }

    #[test]
    fn failed_write_leaves_no_file_and_failure_is_marked() {
        let root = scratch("fail");
        let mut dir = RunDir::create(&root, "dycurv test").unwrap();
        let th = {
            let mut t = TimeHistory::new(vec![Column::new("t", "s")]).unwrap();
            t.push_row(&[0.0]).unwrap();
            t
        };
        dir.write_csv("kept.csv", "results up to the failure", &th)
            .unwrap();
        let err = dir.write_with("broken.csv", "never completed", |p| {
            fs::write(p, "t [s]\n0.0\n0.1").unwrap();
            Err(OutputError::Data("simulated failure half-way".into()))
        });
        assert!(err.is_err());
        assert!(
            !root.join("broken.csv").exists(),
            "half-written file must not appear"
        );
        assert!(!root.join(".partial-broken.csv").exists());
        dir.fail(&"solver failure: step size too small at t = 1.375 s")
            .unwrap();
        let marker = fs::read_to_string(root.join(INCOMPLETE_MARKER)).unwrap();
        assert!(marker.contains("FAILED"));
        assert!(marker.contains("step size too small at t = 1.375 s"));
        assert!(marker.contains("file: kept.csv"));
        assert!(
            !root.join(MANIFEST).exists(),
            "a failed run has no manifest"
        );
        assert!(root.join("kept.csv").is_file());

        // Re-using the folder cleans the failed run's files and marker.
        let dir = RunDir::create(&root, "dycurv test again").unwrap();
        assert!(!root.join("kept.csv").exists());
        dir.finish().unwrap();
        fs::remove_dir_all(&root).unwrap();
    }

    #[test]
    fn marker_lists_each_file_as_it_is_finished_and_the_next_run_removes_them() {
        let root = scratch("killed");
        let mut dir = RunDir::create(&root, "dycurv killed").unwrap();
        dir.write_bytes("history.csv", "h", b"t\n").unwrap();
        // the state a kill leaves: the marker already names the finished file
        let marker = fs::read_to_string(root.join(INCOMPLETE_MARKER)).unwrap();
        assert!(marker.contains("has not finished"), "{marker}");
        assert!(marker.contains("file: history.csv"), "{marker}");
        dir.write_bytes("summary.json", "s", b"{}").unwrap();
        let marker = fs::read_to_string(root.join(INCOMPLETE_MARKER)).unwrap();
        assert!(marker.contains("file: summary.json"), "{marker}");
        std::mem::forget(dir); // killed: no drop, no failure text
        fs::write(root.join("notes.txt"), "mine").unwrap();
        let mut dir = RunDir::create(&root, "dycurv next").unwrap();
        assert!(!root.join("history.csv").exists());
        assert!(!root.join("summary.json").exists());
        assert!(
            root.join("notes.txt").is_file(),
            "a file no run listed stays"
        );
        dir.write_bytes("track.csv", "t", b"s\n").unwrap();
        dir.finish().unwrap();
        fs::remove_dir_all(&root).unwrap();
    }

    #[test]
    fn the_sub_runs_of_an_earlier_run_are_removed() {
        let root = scratch("batch");
        let mut dir = RunDir::create(&root, "dycurv batch").unwrap();
        dir.write_bytes("batch.csv", "b", b"x").unwrap();
        for case in ["a", "b"] {
            let mut c = RunDir::create(root.join("cases").join(case), "case").unwrap();
            c.write_bytes("summary.json", "s", b"{}").unwrap();
            c.finish().unwrap();
        }
        // a folder of the user's inside is kept, with what it holds
        fs::create_dir_all(root.join("cases").join("mine")).unwrap();
        fs::write(root.join("cases").join("mine").join("x.txt"), "x").unwrap();
        fs::create_dir_all(root.join("empty")).unwrap();
        dir.finish().unwrap();
        let dir = RunDir::create(&root, "dycurv run").unwrap();
        assert!(!root.join("batch.csv").exists());
        assert!(!root.join("cases").join("a").exists());
        assert!(!root.join("cases").join("b").exists());
        assert!(root.join("cases").join("mine").join("x.txt").is_file());
        assert!(
            root.join("empty").is_dir(),
            "an empty folder no run made stays"
        );
        dir.finish().unwrap();
        fs::remove_dir_all(&root).unwrap();
    }

    #[test]
    fn a_folder_killed_while_its_first_marker_was_written_is_reused() {
        let root = std::env::temp_dir().join(format!("dycurv-rundir-first-{}", std::process::id()));
        let _ = fs::remove_dir_all(&root);
        fs::create_dir_all(&root).unwrap();
        fs::write(root.join(partial_name(INCOMPLETE_MARKER)), b"half").unwrap();
        let dir = RunDir::create(&root, "dycurv test").expect("reused");
        dir.finish().unwrap();
        assert!(!root.join(partial_name(INCOMPLETE_MARKER)).exists());
        // anything else beside it keeps the folder foreign
        let other = root.with_extension("foreign");
        let _ = fs::remove_dir_all(&other);
        fs::create_dir_all(&other).unwrap();
        fs::write(other.join(partial_name(INCOMPLETE_MARKER)), b"half").unwrap();
        fs::write(other.join("notes.txt"), b"mine").unwrap();
        assert!(matches!(
            RunDir::create(&other, "dycurv test"),
            Err(OutputError::ForeignDirectory(_))
        ));
        fs::remove_dir_all(&root).unwrap();
        fs::remove_dir_all(&other).unwrap();
    }

    #[test]
    fn dropped_run_is_marked_incomplete() {
        let root = scratch("drop");
        {
            let mut dir = RunDir::create(&root, "dycurv test").unwrap();
            dir.write_bytes("a.txt", "a", b"1").unwrap();
        }
        let marker = fs::read_to_string(root.join(INCOMPLETE_MARKER)).unwrap();
        assert!(marker.contains("ended without finishing"));
        assert!(marker.contains("file: a.txt"));
        fs::remove_dir_all(&root).unwrap();
    }

    #[test]
    fn foreign_folder_and_bad_names_are_refused() {
        let root = scratch("foreign");
        fs::create_dir_all(&root).unwrap();
        fs::write(root.join("thesis.tex"), "precious").unwrap();
        let e = RunDir::create(&root, "dycurv test").unwrap_err();
        assert!(matches!(e, OutputError::ForeignDirectory(_)));
        assert_eq!(e.exit_code(), 2);
        assert_eq!(
            fs::read_to_string(root.join("thesis.tex")).unwrap(),
            "precious"
        );
        fs::remove_dir_all(&root).unwrap();

        let root = scratch("names");
        let mut dir = RunDir::create(&root, "dycurv test").unwrap();
        for bad in [
            "",
            "../x",
            "/etc/passwd",
            ".hidden",
            "manifest.json",
            "INCOMPLETE",
        ] {
            assert!(dir.write_bytes(bad, "", b"").is_err(), "{bad:?}");
        }
        dir.write_bytes("x.txt", "", b"").unwrap();
        assert!(dir.write_bytes("x.txt", "", b"").is_err(), "duplicate");
        dir.finish().unwrap();
        fs::remove_dir_all(&root).unwrap();
    }
}
