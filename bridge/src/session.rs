//! The zenoh session of one bridge: peer mode, listening only where it is told,
//! connecting only to the endpoints it is given, no multicast scouting, and
//! user/password authentication both ways.

use crate::BridgeError;
use crate::credentials::Credentials;
use std::path::Path;

/// Where a session listens and what it connects to.
#[derive(Debug, Clone, Default)]
pub struct Endpoints {
    /// The one endpoint it listens on (none: it only connects).
    pub listen: Option<String>,
    /// Endpoints it connects to (and reconnects to after a drop).
    pub connect: Vec<String>,
}

/// A zenoh config for `endpoints`, authenticated with `cred`; the peer dictionary
/// (who may connect) is written to `dictionary_file` with mode 0600.
pub fn config(
    endpoints: &Endpoints,
    cred: &Credentials,
    dictionary_file: &Path,
) -> Result<zenoh::Config, BridgeError> {
    write_private(dictionary_file, &cred.dictionary())?;
    let mut c = zenoh::Config::default();
    let json = |v: serde_json::Value| v.to_string();
    let dict = dictionary_file.to_str().ok_or_else(|| {
        BridgeError::Config(format!("{} is not UTF-8", dictionary_file.display()))
    })?;
    let settings = [
        ("mode", json("peer".into())),
        (
            "listen/endpoints",
            json(serde_json::json!(
                endpoints.listen.iter().collect::<Vec<_>>()
            )),
        ),
        (
            "connect/endpoints",
            json(serde_json::json!(endpoints.connect)),
        ),
        // Keep retrying a configured peer forever, in the background.
        ("connect/timeout_ms", "-1".into()),
        ("connect/exit_on_failure", "false".into()),
        (
            "connect/retry",
            "{ period_init_ms: 200, period_max_ms: 1000, period_increase_factor: 2 }".into(),
        ),
        // Peers are named, never discovered on the LAN.
        ("scouting/multicast/enabled", "false".into()),
        ("transport/auth/usrpwd/user", json(cred.user.clone().into())),
        (
            "transport/auth/usrpwd/password",
            json(cred.password.clone().into()),
        ),
        ("transport/auth/usrpwd/dictionary_file", json(dict.into())),
    ];
    for (key, value) in settings {
        c.insert_json5(key, &value)
            .map_err(|e| BridgeError::Config(format!("{key} = {value}: {e}")))?;
    }
    Ok(c)
}

/// Opens a session with `config`.
pub fn open(config: zenoh::Config) -> Result<zenoh::Session, BridgeError> {
    use zenoh::Wait;
    zenoh::open(config)
        .wait()
        .map_err(|e| BridgeError::Zenoh(format!("opening the session: {e}")))
}

fn write_private(path: &Path, text: &str) -> Result<(), BridgeError> {
    use std::io::Write;
    let io = |e: std::io::Error| BridgeError::Config(format!("writing {}: {e}", path.display()));
    let mut o = std::fs::OpenOptions::new();
    o.write(true).create(true).truncate(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        o.mode(0o600);
    }
    let mut f = o.open(path).map_err(io)?;
    f.write_all(text.as_bytes()).map_err(io)
}
