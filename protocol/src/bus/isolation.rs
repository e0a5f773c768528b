//! Bus isolation: each run gets its own iceoryx2 prefix and root folder, so that
//! runs (and tests) on one host never see each other's services.

use super::{BusError, ipc};
use iceoryx2::prelude::*;
use std::path::Path;

/// An iceoryx2 config isolated to one run: its own prefix and root folder (created
/// with mode 0700 so that other users cannot read its shared-memory bookkeeping).
///
/// The prefix must be short ASCII without `/` (iceoryx2 panics on resource paths
/// over 255 bytes, so keep prefix and root short).
pub fn isolated_config(prefix: &str, root: &Path) -> Result<Config, BusError> {
    if prefix.is_empty()
        || prefix.len() > 40
        || !prefix
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-')
    {
        return Err(BusError::Isolation(format!(
            "prefix '{prefix}' must be 1-40 ASCII letters, digits, '_' or '-'"
        )));
    }
    let root_str = root
        .to_str()
        .ok_or_else(|| BusError::Isolation(format!("root {} is not UTF-8", root.display())))?;
    if root_str.len() > 100 {
        return Err(BusError::Isolation(format!(
            "root {root_str} is longer than 100 bytes"
        )));
    }
    std::fs::create_dir_all(root)
        .map_err(|e| BusError::Isolation(format!("creating {root_str}: {e}")))?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(root, std::fs::Permissions::from_mode(0o700))
            .map_err(|e| BusError::Isolation(format!("chmod {root_str}: {e}")))?;
    }
    let mut cfg = Config::default();
    cfg.global.prefix = FileName::new(format!("{prefix}_").as_bytes())
        .map_err(|e| BusError::Isolation(format!("prefix: {e:?}")))?;
    let with_slash = if root_str.ends_with('/') {
        root_str.to_string()
    } else {
        format!("{root_str}/")
    };
    cfg.global.set_root_path(
        &iceoryx2::prelude::Path::new(with_slash.as_bytes())
            .map_err(|e| BusError::Isolation(format!("root: {e:?}")))?,
    );
    Ok(cfg)
}

/// A node on the bus of one run, isolated by `prefix` and `root` (see
/// [`isolated_config`]).
pub fn node(prefix: &str, root: &Path) -> Result<Node<ipc::Service>, BusError> {
    node_with(&isolated_config(prefix, root)?)
}

/// A node on iceoryx2's shared default bus, where agents outside any run (another
/// team's trainer querying a reward server) find its services.
pub fn shared_node() -> Result<Node<ipc::Service>, BusError> {
    node_with(Config::global_config())
}

/// [`node`] with `Some((prefix, root))`, [`shared_node`] with `None`: a role that
/// runs inside a run or on its own (the recorder, a reward server and its clients).
pub fn node_for(isolation: Option<(&str, &Path)>) -> Result<Node<ipc::Service>, BusError> {
    match isolation {
        Some((prefix, root)) => node(prefix, root),
        None => shared_node(),
    }
}

fn node_with(config: &Config) -> Result<Node<ipc::Service>, BusError> {
    NodeBuilder::new()
        .config(config)
        .create::<ipc::Service>()
        .map_err(ipc("node"))
}
