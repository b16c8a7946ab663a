//! One tab's outgoing messages: a queue bounded by bytes. The session puts messages in
//! ([`Outbox`]); the tab's WebSocket task takes them out ([`Inbox`]). A tab that stops reading
//! (a frozen page, a client that never reads) fills its queue; past [`MAX_QUEUED_BYTES`] the
//! tab is dropped rather than buffered, so one slow tab cannot grow the studio's memory.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use tokio::sync::Notify;
use tokio::sync::mpsc::{UnboundedReceiver, UnboundedSender, unbounded_channel};

/// The most bytes waiting for one tab. A message larger than this still goes to a tab whose
/// queue is empty (a motion of a million frames), so a tab that reads always gets everything.
pub const MAX_QUEUED_BYTES: usize = 64 << 20;

/// A message for one tab: JSON text, or a binary frame of [`crate::wire::frame`].
#[derive(Debug, Clone)]
pub enum Out {
    Text(String),
    Binary(Vec<u8>),
}

impl Out {
    fn len(&self) -> usize {
        match self {
            Out::Text(t) => t.len(),
            Out::Binary(b) => b.len(),
        }
    }
}

#[derive(Debug, Default)]
struct Shared {
    queued: AtomicUsize,
    dropped: AtomicBool,
    wake: Notify,
}

/// The session's end of a tab's queue.
#[derive(Debug, Clone)]
pub struct Outbox {
    tx: UnboundedSender<Out>,
    shared: Arc<Shared>,
}

/// The WebSocket's end of a tab's queue.
#[derive(Debug)]
pub struct Inbox {
    rx: UnboundedReceiver<Out>,
    shared: Arc<Shared>,
}

/// A new tab's queue.
pub fn queue() -> (Outbox, Inbox) {
    let (tx, rx) = unbounded_channel();
    let shared = Arc::new(Shared::default());
    (
        Outbox {
            tx,
            shared: shared.clone(),
        },
        Inbox { rx, shared },
    )
}

impl Outbox {
    /// Queues `out`, unless the tab is too far behind: then the tab is marked dropped, this
    /// and every later message are let go, and its WebSocket closes.
    pub fn push(&self, out: Out) {
        let s = &self.shared;
        if s.dropped.load(Ordering::Relaxed) {
            return;
        }
        let len = out.len();
        let before = s.queued.fetch_add(len, Ordering::Relaxed);
        if before > 0 && before + len > MAX_QUEUED_BYTES {
            s.queued.fetch_sub(len, Ordering::Relaxed);
            s.dropped.store(true, Ordering::Relaxed);
            s.wake.notify_one();
            return;
        }
        if self.tx.send(out).is_err() {
            s.queued.fetch_sub(len, Ordering::Relaxed);
        }
    }

    /// Whether the tab was dropped for not reading.
    pub fn dropped(&self) -> bool {
        self.shared.dropped.load(Ordering::Relaxed)
    }
}

impl Inbox {
    /// The next message (`None` once the session let the tab go), or `None` at once when the
    /// tab was dropped.
    pub async fn recv(&mut self) -> Option<Out> {
        if self.shared.dropped.load(Ordering::Relaxed) {
            return None;
        }
        tokio::select! {
            out = self.rx.recv() => out,
            () = self.shared.wake.notified() => None,
        }
    }

    /// Resolves when the tab is dropped: a send to a socket that is not read waits on it.
    pub async fn dropped(&self) {
        if !self.shared.dropped.load(Ordering::Relaxed) {
            self.shared.wake.notified().await;
        }
    }

    /// The next message if one is waiting, without waiting (for tests).
    pub fn try_recv(&mut self) -> Option<Out> {
        let out = self.rx.try_recv().ok()?;
        self.sent(&out);
        Some(out)
    }

    /// `out` has gone onto the socket.
    pub fn sent(&self, out: &Out) {
        self.shared.queued.fetch_sub(out.len(), Ordering::Relaxed);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_tab_that_does_not_read_is_dropped_past_the_cap() {
        let (outbox, mut inbox) = queue();
        let big = || Out::Binary(vec![0; 10 << 20]);
        for _ in 0..6 {
            outbox.push(big());
        }
        assert!(!outbox.dropped(), "60 MiB fit");
        outbox.push(big());
        assert!(outbox.dropped(), "70 MiB do not");
        // What was queued before stays bounded; nothing more is taken.
        assert_eq!(inbox.shared.queued.load(Ordering::Relaxed), 60 << 20);
        outbox.push(Out::Text("x".into()));
        let runtime = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .unwrap();
        assert!(runtime.block_on(inbox.recv()).is_none());
    }

    #[test]
    fn a_tab_that_reads_gets_even_a_message_over_the_cap() {
        let (outbox, mut inbox) = queue();
        outbox.push(Out::Binary(vec![0; MAX_QUEUED_BYTES + 1]));
        assert!(!outbox.dropped());
        let runtime = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .unwrap();
        let out = runtime.block_on(inbox.recv()).unwrap();
        inbox.sent(&out);
        outbox.push(Out::Binary(vec![0; MAX_QUEUED_BYTES + 1]));
        assert!(!outbox.dropped(), "the queue was empty again");
    }
}
