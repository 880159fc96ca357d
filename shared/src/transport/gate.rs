//! The receive-side gate of one stream: the codec's envelope check ([`precheck`]) run on
//! each payload before it takes a queue slot, with a count of the payloads refused.
//!
//! It runs in receive callbacks (Zenoh's threads) and is shared with the loop, which
//! collects the refusals once per tick. It never blocks: the count is an atomic, and the
//! latest refusal's reason is kept only when its lock is free at that moment.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;

use crate::error::CodecError;
use crate::msg::codec::precheck;

/// Payloads a gate refused since the loop last asked.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Refusals {
    /// How many.
    pub count: u64,
    /// Why the latest one (or a recent one) was refused.
    pub last: Option<CodecError>,
}

/// Envelope check and refusal count of one receive stream.
#[derive(Debug)]
pub struct Gate {
    kind: u8,
    refused: AtomicU64,
    last: Mutex<Option<CodecError>>,
}

impl Gate {
    /// A gate admitting only valid envelopes of message kind `kind`.
    pub fn new(kind: u8) -> Self {
        Self {
            kind,
            refused: AtomicU64::new(0),
            last: Mutex::new(None),
        }
    }

    /// The message kind this gate admits.
    pub fn kind(&self) -> u8 {
        self.kind
    }

    /// Whether `payload` has a valid envelope of the gate's kind; counts it when not.
    pub fn admit(&self, payload: &[u8]) -> bool {
        match precheck(payload, self.kind) {
            Ok(()) => true,
            Err(e) => {
                self.refused.fetch_add(1, Ordering::Relaxed);
                if let Ok(mut last) = self.last.try_lock() {
                    *last = Some(e);
                }
                false
            }
        }
    }

    /// The refusals since the previous call, resetting them.
    pub fn take(&self) -> Refusals {
        let count = self.refused.swap(0, Ordering::Relaxed);
        let last = if count == 0 {
            None
        } else {
            self.last.lock().ok().and_then(|mut l| l.take())
        };
        Refusals { count, last }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msg::codec::{seal, WIRE_VERSION};
    use crate::msg::{SiteStatus, WireMessage};

    #[test]
    fn refuses_and_counts_bad_envelopes_only() {
        let gate = Gate::new(SiteStatus::KIND);
        let good = seal(vec![b'T', b'L', WIRE_VERSION, SiteStatus::KIND, 1, 2]);
        assert!(gate.admit(&good));
        assert_eq!(gate.take(), Refusals::default());
        let mut crc = good.clone();
        crc[4] ^= 0x80;
        assert!(!gate.admit(&crc));
        assert!(!gate.admit(b"no"));
        let r = gate.take();
        assert_eq!(r.count, 2);
        assert!(matches!(r.last, Some(CodecError::TooShort { len: 2, .. })));
        assert_eq!(gate.take(), Refusals::default(), "taking resets");
    }
}
