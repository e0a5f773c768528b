//! One run per run folder: an advisory lock on `<out>/run.lock`.

use anyhow::{Context, Result, bail};
use std::path::Path;
use std::time::{Duration, Instant};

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
        if !try_take(&file, &path)? {
            bail!(
                "{} is in use by another run ({}): wait for it, stop it, or give this run \
                 another folder",
                out.display(),
                holder(&path)
            );
        }
        use std::io::Write;
        file.set_len(0)?;
        write!(file, "pid {}", std::process::id())
            .with_context(|| format!("writing {}", path.display()))?;
        Ok(Self { _file: file })
    }

    /// Waits while another process holds `out` (a second campaign, or a cross-engine
    /// run, learning the reward this one needs), saying once who holds it; returns at
    /// once when no one does. The caller then looks again at what the folder holds.
    /// Ctrl-C or SIGTERM while waiting ends it with [`Interrupted`](super::Interrupted).
    pub fn wait_free(out: &Path) -> Result<()> {
        Self::wait_free_polling(out, Duration::from_secs(2))
    }

    /// [`Self::wait_free`], looking again every `every`.
    fn wait_free_polling(out: &Path, every: Duration) -> Result<()> {
        let path = out.join("run.lock");
        // No lock file: no run ever took the folder.
        let Ok(file) = std::fs::OpenOptions::new().read(true).open(&path) else {
            return Ok(());
        };
        if is_free(&file, &path)? {
            return Ok(());
        }
        crate::say!(
            "{} is in use by another run ({}): waiting for it to finish",
            out.display(),
            holder(&path)
        );
        let rt = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .context("starting the runtime that waits")?;
        rt.block_on(async {
            // Signals, not a plain sleep: once a run has installed the handlers, Ctrl-C
            // no longer ends the process by itself.
            let mut signals = super::signals::Signals::new()?;
            let mut next = Instant::now() + every;
            loop {
                if let Some(why) = signals.next().await {
                    return Err(super::Interrupted {
                        why,
                        detail: format!("while waiting for {}", out.display()),
                    }
                    .into());
                }
                if Instant::now() >= next {
                    if is_free(&file, &path)? {
                        return Ok(());
                    }
                    next = Instant::now() + every;
                }
            }
        })
    }
}

/// Takes the lock on `file` (the lock file at `path`) if no process holds it: `false`
/// when another does.
fn try_take(file: &std::fs::File, path: &Path) -> Result<bool> {
    match file.try_lock() {
        Ok(()) => Ok(true),
        Err(std::fs::TryLockError::WouldBlock) => Ok(false),
        Err(std::fs::TryLockError::Error(e)) => {
            Err(e).with_context(|| format!("locking {}", path.display()))
        }
    }
}

/// Whether no process holds the lock on `file` (taken and given back at once).
fn is_free(file: &std::fs::File, path: &Path) -> Result<bool> {
    let free = try_take(file, path)?;
    if free {
        file.unlock()
            .with_context(|| format!("unlocking {}", path.display()))?;
    }
    Ok(free)
}

/// Who holds the lock file at `path`, as it says (`pid N`), or nothing.
fn holder(path: &Path) -> String {
    std::fs::read_to_string(path)
        .unwrap_or_default()
        .trim()
        .to_string()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Arc;
    use std::sync::atomic::{AtomicBool, Ordering};

    #[test]
    fn wait_free_returns_at_once_on_a_free_folder() -> Result<()> {
        let dir = std::env::temp_dir().join(format!("darl-lock-free-{}", std::process::id()));
        // Never locked, then locked and given back.
        RunLock::wait_free_polling(&dir, Duration::from_millis(10))?;
        drop(RunLock::acquire(&dir)?);
        RunLock::wait_free_polling(&dir, Duration::from_millis(10))?;
        std::fs::remove_dir_all(&dir)?;
        Ok(())
    }

    #[test]
    fn wait_free_waits_for_the_holder() -> Result<()> {
        let dir = std::env::temp_dir().join(format!("darl-lock-wait-{}", std::process::id()));
        let held = RunLock::acquire(&dir)?;
        // A second taker is refused while the first holds the folder.
        assert!(RunLock::acquire(&dir).is_err());
        let released = Arc::new(AtomicBool::new(false));
        let flag = released.clone();
        let holder = std::thread::spawn(move || {
            std::thread::sleep(Duration::from_millis(200));
            flag.store(true, Ordering::SeqCst);
            drop(held);
        });
        RunLock::wait_free_polling(&dir, Duration::from_millis(10))?;
        assert!(
            released.load(Ordering::SeqCst),
            "returned while the folder was held"
        );
        holder.join().expect("the holder thread");
        // And the folder can be taken now.
        drop(RunLock::acquire(&dir)?);
        std::fs::remove_dir_all(&dir)?;
        Ok(())
    }
}
