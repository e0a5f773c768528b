//! zenoh's user/password authentication as the bridge configures it, on loopback:
//! a peer with the run's credentials is connected, one with others is refused.

#![cfg(feature = "zenoh")]

use darl_bridge::Credentials;
use darl_bridge::session::{self, Endpoints};
use std::time::{Duration, Instant};

fn cred(user: &str, password: &str) -> Credentials {
    Credentials {
        user: user.into(),
        password: password.into(),
    }
}

/// Peers `listener` sees within `within`.
fn peers_after(listener: &zenoh::Session, within: Duration, want: usize) -> usize {
    use zenoh::Wait;
    let t0 = Instant::now();
    loop {
        let n = listener.info().peers_zid().wait().count();
        if n >= want || t0.elapsed() > within {
            return n;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

#[test]
fn a_peer_with_the_runs_credentials_connects_and_one_without_is_refused() {
    let dir = std::env::temp_dir().join(format!("darl-bridge-auth-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    // A port of its own: pid-derived, away from zenoh's default 7447.
    let port = 20000 + (std::process::id() % 20000) as u16;
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let listen = Endpoints {
        listen: Some(endpoint.clone()),
        connect: vec![],
    };
    let run = cred("darl", "right-secret");
    let home = session::open(session::config(&listen, &run, &dir.join("home")).expect("config"))
        .expect("listener opens");
    let join = Endpoints {
        listen: None,
        connect: vec![endpoint],
    };
    let wrong = session::open(
        session::config(&join, &cred("darl", "wrong-secret"), &dir.join("wrong")).expect("config"),
    )
    .expect("a session opens even when its peer refuses it");
    assert_eq!(
        peers_after(&home, Duration::from_secs(3), 1),
        0,
        "the wrong password was let in"
    );
    let stranger = session::open(
        session::config(&join, &cred("eve", "right-secret"), &dir.join("eve")).expect("config"),
    )
    .expect("opens");
    assert_eq!(
        peers_after(&home, Duration::from_secs(2), 1),
        0,
        "an unknown user was let in"
    );
    let right = session::open(session::config(&join, &run, &dir.join("right")).expect("config"))
        .expect("opens");
    assert_eq!(
        peers_after(&home, Duration::from_secs(10), 1),
        1,
        "the run's own credentials were refused"
    );
    drop((wrong, stranger, right, home));
    let _ = std::fs::remove_dir_all(&dir);
}
