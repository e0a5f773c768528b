//! zenoh key expressions of one run, all under its run key (`darl/run/<hash>`), so
//! that two runs on the same network never see each other's messages.

/// The keys of one run.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Keys {
    root: String,
}

impl Keys {
    /// The keys under `run_key`, which must be a plain key (letters, digits, `-`,
    /// `_`, `/`; no wildcards).
    pub fn new(run_key: &str) -> Result<Self, String> {
        let ok = !run_key.is_empty()
            && !run_key.starts_with('/')
            && !run_key.ends_with('/')
            && !run_key.contains("//")
            && run_key
                .bytes()
                .all(|b| b.is_ascii_alphanumeric() || b"-_/".contains(&b));
        if !ok {
            return Err(format!(
                "run key '{run_key}' must be letters, digits, '-', '_' and single '/' between parts"
            ));
        }
        Ok(Self {
            root: run_key.into(),
        })
    }

    /// The learner's policies.
    pub fn policy(&self) -> String {
        format!("{}/policy", self.root)
    }

    /// Control commands.
    pub fn control(&self) -> String {
        format!("{}/control", self.root)
    }

    /// Trajectory chunks from `host`.
    pub fn trajectory(&self, host: &str) -> String {
        format!("{}/trajectory/{host}", self.root)
    }

    /// Trajectory chunks from every host.
    pub fn trajectory_all(&self) -> String {
        format!("{}/trajectory/*", self.root)
    }

    /// Heartbeats from `host`.
    pub fn heartbeat(&self, host: &str) -> String {
        format!("{}/heartbeat/{host}", self.root)
    }

    /// Heartbeats from every host.
    pub fn heartbeat_all(&self) -> String {
        format!("{}/heartbeat/*", self.root)
    }

    /// Receipts of the chunks `host` sent.
    pub fn ack(&self, host: &str) -> String {
        format!("{}/ack/{host}", self.root)
    }

    /// The host a per-host key names (its last part).
    pub fn host_of(key: &str) -> &str {
        key.rsplit('/').next().unwrap_or(key)
    }
}

/// The run key of a topology's text: every host reads the same topology file, so
/// every host derives the same key without being told.
pub fn run_key(topology_text: &str) -> String {
    format!("darl/run/{:08x}", crc32(topology_text.as_bytes()))
}

fn crc32(data: &[u8]) -> u32 {
    crc32fast::hash(data)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_sit_under_the_run_key_and_name_their_host() {
        let k = Keys::new("darl/run/0a1b2c3d").expect("ok");
        assert_eq!(k.trajectory("b"), "darl/run/0a1b2c3d/trajectory/b");
        assert_eq!(Keys::host_of(&k.trajectory("host-c")), "host-c");
        assert_eq!(k.ack("b"), "darl/run/0a1b2c3d/ack/b");
        for bad in ["", "/x", "x/", "a//b", "a/*", "a/**", "a b"] {
            assert!(Keys::new(bad).is_err(), "{bad:?}");
        }
    }

    #[test]
    fn the_run_key_is_the_crc_of_the_topology() {
        // The standard check value of CRC-32/IEEE.
        assert_eq!(crc32(b"123456789"), 0xcbf4_3926);
        assert_eq!(
            run_key("task = \"hopper\"\n"),
            run_key("task = \"hopper\"\n")
        );
        assert_ne!(run_key("seed = 1\n"), run_key("seed = 2\n"));
    }
}
