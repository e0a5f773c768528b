//! Exactly-once delivery of trajectory chunks over a link that may drop: the
//! sending bridge numbers each chunk and keeps it until the receiving bridge
//! acknowledges it, resending what is unacknowledged after a while ([`Outbox`]);
//! the receiver republishes a `(epoch, seq)` only the first time it sees it and
//! acknowledges every copy ([`Inbox`]). At least once plus deduplication is
//! exactly once, whatever the link did in between.

use std::collections::{BTreeMap, HashSet};
use std::time::{Duration, Instant};

/// Chunks sent and not yet acknowledged, by sequence number.
#[derive(Debug)]
pub struct Outbox {
    epoch: u64,
    next_seq: u64,
    resend_after: Duration,
    pending: BTreeMap<u64, Pending>,
    resent: u64,
}

#[derive(Debug)]
struct Pending {
    bytes: Vec<u8>,
    sent: Instant,
}

impl Outbox {
    /// An empty outbox of the bridge with `epoch`; unacknowledged chunks go again
    /// every `resend_after`.
    pub fn new(epoch: u64, resend_after: Duration) -> Self {
        Self {
            epoch,
            next_seq: 0,
            resend_after,
            pending: BTreeMap::new(),
            resent: 0,
        }
    }

    /// The bridge's epoch.
    pub fn epoch(&self) -> u64 {
        self.epoch
    }

    /// Numbers the next chunk: `encode(seq)` makes its bytes, which are kept until
    /// acknowledged and returned for the first send.
    pub fn push(&mut self, now: Instant, encode: impl FnOnce(u64) -> Vec<u8>) -> &[u8] {
        let seq = self.next_seq;
        self.next_seq += 1;
        let p = self.pending.entry(seq).or_insert(Pending {
            bytes: encode(seq),
            sent: now,
        });
        &p.bytes
    }

    /// Marks `(epoch, seq)` received; an ack for another epoch (a predecessor's) or
    /// a repeated one changes nothing. Returns whether it removed a chunk.
    pub fn ack(&mut self, epoch: u64, seq: u64) -> bool {
        epoch == self.epoch && self.pending.remove(&seq).is_some()
    }

    /// The chunks due for a resend at `now` (oldest first), marked as sent again.
    pub fn due(&mut self, now: Instant) -> Vec<&[u8]> {
        let after = self.resend_after;
        let mut out = Vec::new();
        for p in self.pending.values_mut() {
            if now.duration_since(p.sent) >= after {
                p.sent = now;
                out.push(p.bytes.as_slice());
            }
        }
        self.resent += out.len() as u64;
        out
    }

    /// Chunks not yet acknowledged.
    pub fn pending(&self) -> usize {
        self.pending.len()
    }

    /// Chunks numbered so far.
    pub fn sent(&self) -> u64 {
        self.next_seq
    }

    /// Resends so far.
    pub fn resent(&self) -> u64 {
        self.resent
    }
}

/// The chunks a receiving bridge has republished, by sender.
#[derive(Debug, Default)]
pub struct Inbox {
    seen: HashSet<(String, u64, u64)>,
    duplicates: u64,
}

impl Inbox {
    /// Whether chunk `(epoch, seq)` from `host` is new (and now seen); false for a
    /// copy already republished, which is counted.
    pub fn first_time(&mut self, host: &str, epoch: u64, seq: u64) -> bool {
        let new = self.seen.insert((host.to_string(), epoch, seq));
        if !new {
            self.duplicates += 1;
        }
        new
    }

    /// Chunks republished.
    pub fn delivered(&self) -> usize {
        self.seen.len()
    }

    /// Copies dropped because their chunk was already republished.
    pub fn duplicates(&self) -> u64 {
        self.duplicates
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A link that loses everything while it is down.
    struct Link {
        up: bool,
        delivered: Vec<Vec<u8>>,
    }

    impl Link {
        fn send(&mut self, b: &[u8]) {
            if self.up {
                self.delivered.push(b.to_vec());
            }
        }
    }

    #[test]
    fn a_link_that_drops_then_returns_loses_and_doubles_nothing() {
        let t0 = Instant::now();
        let s = Duration::from_secs(1);
        let mut out = Outbox::new(7, s);
        let mut inbox = Inbox::default();
        let mut link = Link {
            up: true,
            delivered: vec![],
        };
        let mut republished = Vec::new();
        // Chunks 0..3 go while the link is up, 3..6 while it is down; acks of the
        // first two get through, the third's ack is lost with the link.
        for i in 0..6u64 {
            if i == 3 {
                link.up = false;
            }
            let b = out.push(t0, |seq| vec![seq as u8, i as u8]).to_vec();
            link.send(&b);
        }
        for b in std::mem::take(&mut link.delivered) {
            if inbox.first_time("b", 7, b[0] as u64) {
                republished.push(b[1]);
            }
            if b[0] < 2 {
                assert!(out.ack(7, b[0] as u64));
            }
        }
        assert_eq!(out.pending(), 4);
        assert!(out.due(t0 + s / 2).is_empty(), "nothing is due early");
        // The link returns; everything unacknowledged goes again, acks come back.
        link.up = true;
        let again: Vec<Vec<u8>> = out.due(t0 + s).into_iter().map(<[u8]>::to_vec).collect();
        assert_eq!(again.len(), 4);
        for b in again {
            link.send(&b);
        }
        for b in std::mem::take(&mut link.delivered) {
            if inbox.first_time("b", 7, b[0] as u64) {
                republished.push(b[1]);
            }
            out.ack(7, b[0] as u64);
        }
        assert_eq!(
            republished,
            vec![0, 1, 2, 3, 4, 5],
            "each chunk exactly once"
        );
        assert_eq!((out.pending(), out.sent(), out.resent()), (0, 6, 4));
        assert_eq!((inbox.delivered(), inbox.duplicates()), (6, 1));
    }

    #[test]
    fn acks_of_another_epoch_or_repeated_change_nothing() {
        let t0 = Instant::now();
        let mut out = Outbox::new(1, Duration::from_secs(1));
        out.push(t0, |_| vec![1]);
        assert!(!out.ack(2, 0), "a predecessor's ack");
        assert!(out.ack(1, 0));
        assert!(!out.ack(1, 0), "a repeated ack");
        let mut inbox = Inbox::default();
        assert!(inbox.first_time("b", 1, 0));
        assert!(inbox.first_time("b", 2, 0), "a new epoch starts afresh");
        assert!(inbox.first_time("c", 1, 0), "hosts are apart");
        assert!(!inbox.first_time("b", 1, 0));
    }
}
