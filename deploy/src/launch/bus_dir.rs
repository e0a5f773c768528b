//! The run's own bus: an iceoryx2 prefix and root folder no other run shares, its
//! shared-memory segments kept owner-only, and all of it removed when the run ends.

use std::path::PathBuf;

/// The run's iceoryx2 namespace: removed (root folder and /dev/shm segments) on drop.
pub(super) struct BusDir {
    /// The run's iceoryx2 prefix.
    pub prefix: String,
    /// The run's iceoryx2 root folder.
    pub root: PathBuf,
}

impl BusDir {
    pub fn new() -> Self {
        let id = format!("{}{:x}", std::process::id(), rand_suffix());
        Self {
            prefix: format!("darl{id}"),
            root: std::env::temp_dir().join(format!("darl-{id}")),
        }
    }

    fn segments(&self) -> Vec<PathBuf> {
        let Ok(dir) = std::fs::read_dir("/dev/shm") else {
            return Vec::new();
        };
        let head = format!("{}_", self.prefix);
        dir.flatten()
            .filter(|e| e.file_name().to_string_lossy().starts_with(&head))
            .map(|e| e.path())
            .collect()
    }

    /// iceoryx2 makes its node-management segment readable and writable by every
    /// user (0666); all of a run's processes are ours, so owner-only is enough.
    pub fn restrict(&self) {
        #[cfg(unix)]
        for p in self.segments() {
            use std::os::unix::fs::PermissionsExt;
            if let Ok(m) = std::fs::metadata(&p)
                && m.permissions().mode() & 0o077 != 0
            {
                let _ = std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o600));
            }
        }
    }
}

impl Drop for BusDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.root);
        for p in self.segments() {
            let _ = std::fs::remove_file(p);
        }
    }
}

fn rand_suffix() -> u32 {
    use std::hash::{BuildHasher, Hasher};
    let mut h = std::collections::hash_map::RandomState::new().build_hasher();
    h.write_u32(std::process::id());
    h.finish() as u32
}
