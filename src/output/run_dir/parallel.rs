//! Several files of a run written at once, each through the same temporary-name-and-rename
//! path as [`RunDir::write_with`], on as many threads as there are CPUs.

use std::fs;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use super::{partial_name, FileRecord, RunDir};
use crate::output::OutputError;

/// The writer of one file: it gets the temporary path to write to.
pub type FileWriter<'a> = Box<dyn FnOnce(&Path) -> Result<(), OutputError> + Send + 'a>;

/// A file to write: its name in the run folder, its description, and its writer.
pub struct FileJob<'a> {
    /// Name, relative to the run folder (as for [`RunDir::write_with`]).
    pub name: String,
    /// What the file holds, in a sentence.
    pub description: String,
    /// Writes the file to the path it is given.
    pub write: FileWriter<'a>,
}

impl RunDir {
    /// Writes every file of `jobs` as [`RunDir::write_with`] would, the writers running in
    /// parallel (`std::thread::scope`, at most one thread per CPU); the files are then renamed
    /// into place and listed in the order given. After every writer has ended, the first
    /// failure in that order is returned: the files before it are kept and listed, the
    /// others removed.
    pub fn write_all(&mut self, jobs: Vec<FileJob<'_>>) -> Result<Vec<PathBuf>, OutputError> {
        self.check_open()?;
        let mut targets: Vec<(PathBuf, PathBuf)> = Vec::with_capacity(jobs.len());
        for (k, job) in jobs.iter().enumerate() {
            let rel = self.check_name(&job.name)?;
            if jobs[..k].iter().any(|j| j.name == job.name) {
                return Err(OutputError::BadFileName {
                    name: job.name.clone(),
                    reason: "given twice",
                });
            }
            let target = self.root.join(&rel);
            let parent = target.parent().unwrap_or(&self.root).to_path_buf();
            fs::create_dir_all(&parent)
                .map_err(|e| OutputError::io("create folder", &parent, e))?;
            let file_name = target
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            let tmp = parent.join(partial_name(&file_name));
            targets.push((target, tmp));
        }
        let threads = std::thread::available_parallelism()
            .map_or(1, |n| n.get())
            .min(jobs.len())
            .max(1);
        let mut meta = Vec::with_capacity(jobs.len());
        let queue: Mutex<Vec<(usize, FileWriter<'_>)>> = Mutex::new(Vec::new());
        if let Ok(mut q) = queue.lock() {
            for (k, job) in jobs.into_iter().enumerate() {
                meta.push((job.name, job.description));
                q.push((k, job.write));
            }
            // taken from the end: the first file first
            q.reverse();
        }
        let results: Mutex<Vec<Option<Result<(), OutputError>>>> =
            Mutex::new((0..meta.len()).map(|_| None).collect());
        std::thread::scope(|scope| {
            for _ in 0..threads {
                scope.spawn(|| loop {
                    let Some((k, write)) = queue.lock().ok().and_then(|mut q| q.pop()) else {
                        break;
                    };
                    let r = write(&targets[k].1);
                    if let Ok(mut all) = results.lock() {
                        all[k] = Some(r);
                    }
                });
            }
        });
        let results = results
            .into_inner()
            .map_err(|_| OutputError::Data("a file writer panicked".into()))?;
        let mut paths = Vec::new();
        let mut first_error = None;
        for (((name, description), (target, tmp)), r) in meta.into_iter().zip(targets).zip(results)
        {
            let r = r.unwrap_or_else(|| Err(OutputError::Data(format!("{name} was not written"))));
            match (first_error.is_some(), r) {
                (false, Ok(())) => {
                    let bytes = fs::metadata(&tmp)
                        .map_err(|e| OutputError::io("inspect", &tmp, e))?
                        .len();
                    fs::rename(&tmp, &target).map_err(|e| OutputError::io("rename", &tmp, e))?;
                    self.files.push(FileRecord {
                        name,
                        description,
                        bytes,
                    });
                    paths.push(target);
                }
                (false, Err(e)) => {
                    let _ = fs::remove_file(&tmp);
                    first_error = Some(e);
                }
                (true, _) => {
                    let _ = fs::remove_file(&tmp);
                }
            }
        }
        match first_error {
            Some(e) => Err(e),
            None => Ok(paths),
        }
    }
}
