//! Output that is never half-written: files go to a temporary name beside
//! their destination and are renamed into place; output folders are built
//! under a temporary name and renamed as a whole.
//!
//! Nothing spw did not write is lost: an output folder carries a small
//! manifest ([`MANIFEST`], naming the command and the version), and an
//! existing destination is replaced only when it holds that manifest (or is
//! empty, or the caller forces it). A file in its place, a folder spw did not
//! write, and the working folder or one of its parents are refused with the
//! path and what to do instead ([`check_output_dir`]).
//!
//! Temporary names are `.NAME.<pid>.staging` (a folder being built),
//! `.NAME.<pid>.old` (the folder being replaced, for the moment of the swap)
//! and `.NAME.<pid>.tmp` (a file being written). [`remove_staging`] removes
//! this process's live staging folders (the CLI calls it on SIGINT and
//! SIGTERM); a new [`StagedDir`] removes those of processes that no longer
//! exist, putting back an `.old` folder whose replacement never arrived.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use crate::error::{Context, Error, IoContext as _, Result};

/// A hidden temporary name beside `path` (`.name.<pid>.<suffix>`), its
/// folder created: a rename from it to `path` never crosses file systems.
fn sibling(path: &Path, suffix: &str) -> Result<PathBuf> {
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    fs::create_dir_all(dir).io("creating folder", dir)?;
    let name = path
        .file_name()
        .with_context(|| format!("{} does not end in a file or folder name", path.display()))?;
    Ok(dir.join(format!(
        ".{}.{}.{suffix}",
        name.to_string_lossy(),
        std::process::id()
    )))
}

/// Writes `bytes` to `path` atomically (temporary file in the same folder, then rename).
pub fn atomic_write(path: &Path, bytes: &[u8]) -> Result<()> {
    atomic_write_with(path, |w| w.write_all(bytes))
}

/// Writes `path` atomically through `write`, which streams into a buffered
/// temporary file in the same folder; the file is renamed into place only
/// when `write` and the flush succeed, and removed otherwise (whole or not
/// at all, for outputs too large to hold in memory).
pub fn atomic_write_with(
    path: &Path,
    write: impl FnOnce(&mut std::io::BufWriter<fs::File>) -> std::io::Result<()>,
) -> Result<()> {
    let tmp = sibling(path, "tmp")?;
    let result = (|| -> Result<()> {
        let f = fs::File::create(&tmp).io("creating", &tmp)?;
        let mut w = std::io::BufWriter::with_capacity(1 << 16, f);
        write(&mut w).io("writing", &tmp)?;
        let f = w
            .into_inner()
            .map_err(|e| e.into_error())
            .io("writing", &tmp)?;
        f.sync_all().io("writing", &tmp)?;
        fs::rename(&tmp, path).io(&format!("renaming {} to", tmp.display()), path)
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result
}

/// The manifest file of an output folder that spw wrote.
pub const MANIFEST: &str = ".spw-output.json";

/// Who writes output folders in this process, and whether a folder spw did
/// not write may be replaced (the CLI sets both from the command line).
struct Writer {
    command: String,
    force: bool,
}

static WRITER: Mutex<Option<Writer>> = Mutex::new(None);

/// Names the command that writes output folders from now on (recorded in
/// each folder's manifest) and whether `--force` was given: with it, a
/// folder or file that spw did not write may be replaced.
pub fn set_writer(command: &str, force: bool) {
    *WRITER.lock().unwrap_or_else(|e| e.into_inner()) = Some(Writer {
        command: command.to_string(),
        force,
    });
}

fn writer() -> (String, bool) {
    match &*WRITER.lock().unwrap_or_else(|e| e.into_inner()) {
        Some(w) => (w.command.clone(), w.force),
        None => ("library".to_string(), false),
    }
}

/// Whether `dir` holds the manifest of an spw output folder.
pub fn written_by_spw(dir: &Path) -> bool {
    dir.join(MANIFEST).is_file()
}

/// Checks that `target` may become an output folder: absent, an empty
/// folder, or a folder spw wrote; else (a file, a folder spw did not write)
/// only with `force`. The working folder and its parents are never replaced.
pub fn check_output_dir(target: &Path, force: bool) -> Result<()> {
    let meta = match fs::symlink_metadata(target) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(Error::io("reading", target, e)),
        Ok(m) => m,
    };
    if let (Ok(cwd), Ok(abs)) = (std::env::current_dir(), fs::canonicalize(target))
        && cwd.starts_with(&abs)
    {
        return Err(Error::OutputRefused(format!(
            "refusing to write the output folder {}: it is the current folder or one of its parents, \
             which spw never replaces; choose another --out (a new folder)",
            target.display()
        )));
    }
    if force {
        return Ok(());
    }
    if !meta.is_dir() {
        return Err(Error::OutputRefused(format!(
            "refusing to replace {}: it is a file, and spw writes an output folder there; \
             choose another --out, or pass --force to replace the file",
            target.display()
        )));
    }
    let empty = fs::read_dir(target)
        .io("reading folder", target)?
        .next()
        .is_none();
    if empty || written_by_spw(target) {
        return Ok(());
    }
    Err(Error::OutputRefused(format!(
        "refusing to replace {}: it is a folder that spw did not write (it has no {MANIFEST}); \
         choose another --out, or pass --force to replace it and everything in it",
        target.display()
    )))
}

/// [`check_output_dir`] with the `force` of [`set_writer`]: what a command
/// calls before long work, so that a refusal comes at once.
pub fn check_destination(target: &Path) -> Result<()> {
    check_output_dir(target, writer().1)
}

/// The staging folders of this process not yet committed or dropped.
static LIVE: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn live() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    LIVE.lock().unwrap_or_else(|e| e.into_inner())
}

/// Removes this process's staging folders (for a signal handler: the
/// process ends right after). A folder being swapped into place finishes
/// its swap first, so the destination is either the old folder or the new.
/// The lock stays held: no new staging folder starts once this has run.
pub fn remove_staging() {
    let live = live();
    for dir in live.iter() {
        let _ = fs::remove_dir_all(dir);
    }
    std::mem::forget(live);
}

/// Whether process `pid` still exists (Linux: `/proc/<pid>`). Elsewhere
/// every process counts as alive, so nothing is swept.
fn process_exists(pid: u32) -> bool {
    if !Path::new("/proc/self").exists() {
        return true;
    }
    Path::new(&format!("/proc/{pid}")).exists()
}

/// The parts of a temporary name `.NAME.<pid>.<suffix>`.
fn temporary_name(file_name: &str) -> Option<(&str, u32, &str)> {
    let rest = file_name.strip_prefix('.')?;
    let (rest, suffix) = rest.rsplit_once('.')?;
    if !matches!(suffix, "staging" | "old" | "tmp") {
        return None;
    }
    let (name, pid) = rest.rsplit_once('.')?;
    let pid = pid.parse().ok()?;
    (!name.is_empty()).then_some((name, pid, suffix))
}

/// Removes the temporary files and folders of spw processes that no longer
/// exist from `dir`; an `.old` folder whose destination is missing (the
/// process died in the middle of the swap) is put back. Returns what it did,
/// one line per entry.
pub fn sweep_stale(dir: &Path) -> Vec<String> {
    let mut done = Vec::new();
    let Ok(entries) = fs::read_dir(dir) else {
        return done;
    };
    for entry in entries.flatten() {
        let file_name = entry.file_name();
        let Some((name, pid, suffix)) = file_name.to_str().and_then(temporary_name) else {
            continue;
        };
        if pid == std::process::id() || process_exists(pid) {
            continue;
        }
        let path = entry.path();
        let target = dir.join(name);
        if suffix == "old" && !target.exists() {
            if fs::rename(&path, &target).is_ok() {
                done.push(format!("restored {}", target.display()));
            }
            continue;
        }
        let removed = if path.is_dir() {
            fs::remove_dir_all(&path)
        } else {
            fs::remove_file(&path)
        };
        if removed.is_ok() {
            done.push(format!("removed {}", path.display()));
        }
    }
    done
}

/// An output folder under construction: files are written into a staging
/// folder beside the destination, which [`StagedDir::commit`] renames into
/// place (replacing an older folder of that name that spw wrote). Dropped
/// without commit, the staging folder is removed and the destination is
/// left as it was.
#[derive(Debug)]
pub struct StagedDir {
    staging: PathBuf,
    target: PathBuf,
    committed: bool,
}

impl StagedDir {
    /// Starts a folder that will become `target`, after [`check_output_dir`]
    /// (with the `force` of [`set_writer`]) and a sweep of stale temporary
    /// names beside it.
    pub fn new(target: &Path) -> Result<Self> {
        check_destination(target)?;
        let staging = sibling(target, "staging")?;
        if let Some(parent) = staging.parent() {
            sweep_stale(parent);
        }
        if staging.exists() {
            fs::remove_dir_all(&staging).io("clearing", &staging)?;
        }
        let mut live = live();
        fs::create_dir_all(&staging).io("creating folder", &staging)?;
        live.push(staging.clone());
        Ok(StagedDir {
            staging,
            target: target.to_path_buf(),
            committed: false,
        })
    }

    /// The path of a file inside the staging folder.
    pub fn path(&self, name: &str) -> PathBuf {
        self.staging.join(name)
    }

    /// Writes one file into the staging folder.
    pub fn write(&self, name: &str, bytes: &[u8]) -> Result<()> {
        let path = self.path(name);
        fs::write(&path, bytes).io("writing", &path)
    }

    /// The final location.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Writes the manifest and moves the finished folder into place. The
    /// destination is checked again (it may have appeared while the folder
    /// was being built).
    pub fn commit(mut self) -> Result<PathBuf> {
        let (command, force) = writer();
        check_output_dir(&self.target, force)?;
        let manifest = serde_json::json!({
            "written_by": "spw",
            "command": command,
            "version": env!("CARGO_PKG_VERSION"),
        });
        self.write(MANIFEST, format!("{manifest}\n").as_bytes())?;
        // Held through the swap: a signal handler waits for it to finish.
        let mut live = live();
        if fs::symlink_metadata(&self.target).is_ok() {
            let old = self.staging.with_extension("old");
            fs::rename(&self.target, &old).io("moving aside", &self.target)?;
            fs::rename(&self.staging, &self.target).io(
                &format!("renaming {} to", self.staging.display()),
                &self.target,
            )?;
            let _ = if old.is_dir() {
                fs::remove_dir_all(&old)
            } else {
                fs::remove_file(&old)
            };
        } else {
            fs::rename(&self.staging, &self.target).io(
                &format!("renaming {} to", self.staging.display()),
                &self.target,
            )?;
        }
        live.retain(|p| p != &self.staging);
        self.committed = true;
        Ok(self.target.clone())
    }
}

impl Drop for StagedDir {
    fn drop(&mut self) {
        if !self.committed {
            let mut live = live();
            let _ = fs::remove_dir_all(&self.staging);
            live.retain(|p| p != &self.staging);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_dropped_staging_folder_leaves_the_old_output_alone() {
        let base = std::env::temp_dir().join(format!("spw-staged-{}", std::process::id()));
        let target = base.join("run");
        let _ = fs::remove_dir_all(&base);
        let s = StagedDir::new(&target).unwrap();
        s.write("a.txt", b"old").unwrap();
        s.commit().unwrap();
        {
            let s = StagedDir::new(&target).unwrap();
            s.write("a.txt", b"new").unwrap();
        }
        assert_eq!(fs::read_to_string(target.join("a.txt")).unwrap(), "old");
        let s = StagedDir::new(&target).unwrap();
        s.write("a.txt", b"new").unwrap();
        s.commit().unwrap();
        assert_eq!(fs::read_to_string(target.join("a.txt")).unwrap(), "new");
        atomic_write(&base.join("f.txt"), b"x").unwrap();
        assert_eq!(fs::read_to_string(base.join("f.txt")).unwrap(), "x");
        fs::remove_dir_all(&base).unwrap();
    }
}
