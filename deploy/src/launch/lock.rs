//! One run per run folder: an advisory lock on `<out>/run.lock`.

use anyhow::{Context, Result, bail};
use std::path::Path;

/// The exclusive hold of one process on a run folder (`<out>/run.lock`, an advisory
/// file lock the OS releases when the process ends, however it ends): a second run
/// on the same folder is refused instead of mixing its files with the first's.
#[derive(Debug)]
pub struct RunLock {
    _file: std::fs::File,
}

impl RunLock {
    /// Takes the folder (creating it), or fails naming the process that holds it.
    pub fn acquire(out: &Path) -> Result<Self> {
        std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
        let path = out.join("run.lock");
        let mut file = std::fs::OpenOptions::new()
            .create(true)
            .truncate(false)
            .read(true)
            .write(true)
            .open(&path)
            .with_context(|| format!("opening {}", path.display()))?;
        match file.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                let holder = std::fs::read_to_string(&path).unwrap_or_default();
                bail!(
                    "{} is in use by another run ({}): wait for it, stop it, or give this run \
                     another folder",
                    out.display(),
                    holder.trim()
                );
            }
            Err(std::fs::TryLockError::Error(e)) => {
                return Err(e).with_context(|| format!("locking {}", path.display()));
            }
        }
        use std::io::Write;
        file.set_len(0)?;
        write!(file, "pid {}", std::process::id())
            .with_context(|| format!("writing {}", path.display()))?;
        Ok(Self { _file: file })
    }
}
