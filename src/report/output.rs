//! Output that is never half-written: files go to a temporary name beside
//! their destination and are renamed into place; output folders are built
//! under a temporary name and renamed as a whole.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::error::{Context, IoContext as _, Result};

/// A hidden temporary name beside `path` (`.name.<pid>.<suffix>`), its
/// folder created: a rename from it to `path` never crosses file systems.
fn sibling(path: &Path, suffix: &str) -> Result<PathBuf> {
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    fs::create_dir_all(dir).io("creating folder", &dir)?;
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
    let tmp = sibling(path, "tmp")?;
    let result = (|| -> Result<()> {
        let mut f = fs::File::create(&tmp).io("creating", &tmp)?;
        f.write_all(bytes).io("writing", &tmp)?;
        f.sync_all().io("writing", &tmp)?;
        fs::rename(&tmp, path).io(&format!("renaming {} to", tmp.display()), path)
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result
}

/// An output folder under construction: files are written into a staging
/// folder beside the destination, which [`StagedDir::commit`] renames into
/// place (replacing an older folder of that name). Dropped without commit,
/// the staging folder is removed and the destination is left as it was.
#[derive(Debug)]
pub struct StagedDir {
    staging: PathBuf,
    target: PathBuf,
    committed: bool,
}

impl StagedDir {
    /// Starts a folder that will become `target`.
    pub fn new(target: &Path) -> Result<Self> {
        let staging = sibling(target, "staging")?;
        if staging.exists() {
            fs::remove_dir_all(&staging).io("clearing", &staging)?;
        }
        fs::create_dir_all(&staging).io("creating folder", &staging)?;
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

    /// Moves the finished folder into place.
    pub fn commit(mut self) -> Result<PathBuf> {
        if self.target.exists() {
            let old = self.staging.with_extension("old");
            fs::rename(&self.target, &old).io("moving aside", &self.target)?;
            fs::rename(&self.staging, &self.target).io(
                &format!("renaming {} to", self.staging.display()),
                &self.target,
            )?;
            let _ = fs::remove_dir_all(&old);
        } else {
            fs::rename(&self.staging, &self.target).io(
                &format!("renaming {} to", self.staging.display()),
                &self.target,
            )?;
        }
        self.committed = true;
        Ok(self.target.clone())
    }
}

impl Drop for StagedDir {
    fn drop(&mut self) {
        if !self.committed {
            let _ = fs::remove_dir_all(&self.staging);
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
        fs::create_dir_all(&target).unwrap();
        fs::write(target.join("a.txt"), "old").unwrap();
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
