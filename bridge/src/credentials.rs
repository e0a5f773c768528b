//! The run's shared secret: one `user:password` line in a file that only its owner
//! may read. Every bridge of a run presents it to its peers and accepts only peers
//! that present it (zenoh's user/password authentication).

use std::path::Path;

/// A user and password.
#[derive(Clone, PartialEq, Eq)]
pub struct Credentials {
    /// User name.
    pub user: String,
    /// Password.
    pub password: String,
}

impl std::fmt::Debug for Credentials {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        // Never the password: this ends up in logs.
        write!(
            f,
            "Credentials {{ user: {:?}, password: <hidden> }}",
            self.user
        )
    }
}

/// Why a credentials file was refused.
#[derive(Debug, thiserror::Error)]
pub enum CredentialsError {
    /// It cannot be read.
    #[error("reading credentials {path}: {source}")]
    Read {
        /// The file.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// Others may read it.
    #[error("credentials {path} may be read by others (mode {mode:o}); `chmod 600 {path}` first")]
    Exposed {
        /// The file.
        path: String,
        /// Its permission bits.
        mode: u32,
    },
    /// Not one `user:password` line.
    #[error("credentials {path}: {why} (expected one line `user:password`)")]
    Format {
        /// The file.
        path: String,
        /// What is wrong.
        why: &'static str,
    },
}

impl Credentials {
    /// Reads `path`, which must not be readable by group or others.
    pub fn load(path: &Path) -> Result<Self, CredentialsError> {
        let p = path.display().to_string();
        let meta = std::fs::metadata(path).map_err(|source| CredentialsError::Read {
            path: p.clone(),
            source,
        })?;
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let mode = meta.permissions().mode() & 0o777;
            if mode & 0o077 != 0 {
                return Err(CredentialsError::Exposed { path: p, mode });
            }
        }
        #[cfg(not(unix))]
        let _ = meta;
        let text = std::fs::read_to_string(path).map_err(|source| CredentialsError::Read {
            path: p.clone(),
            source,
        })?;
        Self::parse(&text).map_err(|why| CredentialsError::Format { path: p, why })
    }

    /// One `user:password` line (surrounding whitespace ignored).
    pub fn parse(text: &str) -> Result<Self, &'static str> {
        let line = text.trim();
        if line.lines().count() != 1 {
            return Err("not exactly one line");
        }
        let (user, password) = line.split_once(':').ok_or("no ':'")?;
        if user.is_empty() || password.is_empty() {
            return Err("empty user or password");
        }
        if user.contains(char::is_whitespace) || password.contains(char::is_whitespace) {
            return Err("whitespace inside user or password");
        }
        Ok(Self {
            user: user.into(),
            password: password.into(),
        })
    }

    /// The zenoh user/password dictionary that accepts exactly these credentials.
    pub fn dictionary(&self) -> String {
        format!("{}:{}\n", self.user, self.password)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_line_user_password_is_read_and_the_rest_refused() {
        let c = Credentials::parse("  darl:s3cret\n").expect("ok");
        assert_eq!((c.user.as_str(), c.password.as_str()), ("darl", "s3cret"));
        assert!(!format!("{c:?}").contains("s3cret"), "Debug hides it");
        for bad in ["", "darl", ":x", "darl:", "a:b\nc:d", "a b:c"] {
            assert!(Credentials::parse(bad).is_err(), "{bad:?}");
        }
    }

    #[cfg(unix)]
    #[test]
    fn a_file_others_can_read_is_refused() {
        use std::os::unix::fs::PermissionsExt;
        let dir = std::env::temp_dir().join(format!("darl-cred-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let f = dir.join("secret");
        std::fs::write(&f, "u:p\n").expect("write");
        std::fs::set_permissions(&f, std::fs::Permissions::from_mode(0o644)).expect("chmod");
        let e = Credentials::load(&f).expect_err("exposed");
        assert!(e.to_string().contains("chmod 600"), "{e}");
        std::fs::set_permissions(&f, std::fs::Permissions::from_mode(0o600)).expect("chmod");
        assert_eq!(Credentials::load(&f).expect("ok").user, "u");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
