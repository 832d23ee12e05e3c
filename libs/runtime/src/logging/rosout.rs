//! Log lines to `/rosout` (rcl_interfaces/msg/Log), as every rclcpp node sends them, so
//! rqt_console and `ros2 topic echo /rosout` see them.
//!
//! A tracing layer turns each event that passed the node's filter into a `Log` and offers it
//! to a bounded queue; a thread of the node's own publishes from that queue. The layer never
//! waits: when the queue is full the line is dropped and counted. Several nodes in one
//! process (`wia launch`) each have their queue; a line goes to the node created on the
//! thread that logged it, else to the node named like the crate that logged it, else to the
//! first node.

use std::cell::{Cell, RefCell};
use std::fmt::Write as _;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, TrySendError, sync_channel};
use std::sync::{Arc, Mutex, Weak};

use msgs::rcl_interfaces::Log;
use tracing::field::{Field, Visit};
use tracing_subscriber::layer::Context;

/// Lines a node may have queued for `/rosout` before new ones are dropped (rclcpp's
/// `/rosout` history is 1000 deep).
pub const QUEUE: usize = 1000;

/// One node's end of the layer: its logger name and its queue.
struct Sink {
    name: String,
    base_name: String,
    tx: SyncSender<Log>,
    dropped: AtomicU64,
}

/// The nodes of this process that publish `/rosout`, oldest first.
static SINKS: Mutex<Vec<Arc<Sink>>> = Mutex::new(Vec::new());
/// `SINKS.len()`, read without the lock so that a process without nodes pays nothing.
static ACTIVE: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    /// The node created on this thread.
    static THREAD_NODE: RefCell<Weak<Sink>> = const { RefCell::new(Weak::new()) };
    /// Set on the publishing threads: what DDS logs while sending a line is not sent again.
    static PUBLISHING: Cell<bool> = const { Cell::new(false) };
}

/// The tracing layer that feeds every running node's `/rosout` queue.
pub struct RosoutLayer;

impl<S: tracing::Subscriber> tracing_subscriber::Layer<S> for RosoutLayer {
    fn on_event(&self, event: &tracing::Event<'_>, _ctx: Context<'_, S>) {
        if ACTIVE.load(Ordering::Relaxed) == 0 || PUBLISHING.with(Cell::get) {
            return;
        }
        let meta = event.metadata();
        let Some(sink) = sink_for(meta.target()) else {
            return;
        };
        let mut text = Text::default();
        event.record(&mut text);
        let log = Log {
            stamp: msgs::builtin_interfaces::Time::now(),
            level: level_byte(*meta.level()),
            name: sink.name.clone(),
            msg: text.0,
            file: meta.file().unwrap_or_default().to_string(),
            function: meta.module_path().unwrap_or_default().to_string(),
            line: meta.line().unwrap_or_default(),
        };
        if let Err(TrySendError::Full(_)) = sink.tx.try_send(log) {
            sink.dropped.fetch_add(1, Ordering::Relaxed);
        }
    }
}

/// The `Log` severity of a tracing level (ROS has no trace: it is debug).
pub fn level_byte(level: tracing::Level) -> u8 {
    match level {
        tracing::Level::TRACE | tracing::Level::DEBUG => Log::DEBUG,
        tracing::Level::INFO => Log::INFO,
        tracing::Level::WARN => Log::WARN,
        tracing::Level::ERROR => Log::ERROR,
    }
}

/// The node a line logged here from `target` belongs to.
fn sink_for(target: &str) -> Option<Arc<Sink>> {
    if let Some(s) = THREAD_NODE.with(|n| n.borrow().upgrade()) {
        return Some(s);
    }
    let crate_name = target.split("::").next().unwrap_or(target);
    let sinks = SINKS.lock().unwrap_or_else(|e| e.into_inner());
    sinks
        .iter()
        .find(|s| s.base_name == crate_name)
        .or_else(|| sinks.first())
        .cloned()
}

/// The event's message, then its other fields as `name=value`, as the console shows them.
#[derive(Default)]
struct Text(String);

impl Visit for Text {
    fn record_str(&mut self, field: &Field, value: &str) {
        if field.name() == "message" {
            self.0.insert_str(0, value);
        } else {
            let _ = write!(self.0, " {}={value}", field.name());
        }
    }

    fn record_debug(&mut self, field: &Field, value: &dyn std::fmt::Debug) {
        if field.name() == "message" {
            self.0.insert_str(0, &format!("{value:?}"));
        } else {
            let _ = write!(self.0, " {}={value:?}", field.name());
        }
    }
}

/// A node's `/rosout` feed: while it lives, lines logged for the node are handed to
/// `publish` on a thread of its own.
pub struct Rosout {
    sink: Option<Arc<Sink>>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Rosout {
    /// Starts the feed of the node whose logger name is `name` (see
    /// [`super::logger_name`]), with room for `capacity` waiting lines; the current thread
    /// is the node's.
    pub fn start(
        name: &str,
        capacity: usize,
        publish: impl FnMut(Log) + Send + 'static,
    ) -> std::io::Result<Rosout> {
        let (tx, rx) = sync_channel(capacity);
        let thread = std::thread::Builder::new()
            .name(format!("rosout {name}"))
            .spawn(move || publish_all(rx, publish))?;
        let sink = Arc::new(Sink {
            name: name.to_string(),
            base_name: name.rsplit('.').next().unwrap_or(name).to_string(),
            tx,
            dropped: AtomicU64::new(0),
        });
        let mut sinks = SINKS.lock().unwrap_or_else(|e| e.into_inner());
        sinks.push(sink.clone());
        ACTIVE.store(sinks.len(), Ordering::Relaxed);
        drop(sinks);
        THREAD_NODE.with(|n| *n.borrow_mut() = Arc::downgrade(&sink));
        Ok(Rosout {
            sink: Some(sink),
            thread: Some(thread),
        })
    }

    /// Lines dropped so far because the queue was full.
    pub fn dropped(&self) -> u64 {
        self.sink
            .as_ref()
            .map_or(0, |s| s.dropped.load(Ordering::Relaxed))
    }
}

fn publish_all(rx: Receiver<Log>, mut publish: impl FnMut(Log)) {
    PUBLISHING.with(|p| p.set(true));
    for log in rx {
        publish(log);
    }
}

impl Drop for Rosout {
    fn drop(&mut self) {
        let dropped = self.dropped();
        if let Some(sink) = self.sink.take() {
            let mut sinks = SINKS.lock().unwrap_or_else(|e| e.into_inner());
            sinks.retain(|s| !Arc::ptr_eq(s, &sink));
            ACTIVE.store(sinks.len(), Ordering::Relaxed);
        }
        // The sender went with the last Arc (a line being offered holds one briefly), so
        // the thread sends what is queued and ends.
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
        if dropped > 0 {
            tracing::warn!("{dropped} log lines were not sent to /rosout (queue full)");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::mpsc::channel;
    use std::time::{Duration, Instant};
    use tracing_subscriber::layer::SubscriberExt;

    #[test]
    fn lines_reach_the_feed_with_their_fields_and_a_full_queue_drops_without_waiting() {
        let subscriber = tracing_subscriber::registry().with(RosoutLayer);
        tracing::subscriber::with_default(subscriber, || {
            // The publisher is held until the test lets it go, so the queue fills.
            let (gate_tx, gate_rx) = channel::<()>();
            let (out_tx, out_rx) = channel::<Log>();
            let mut first = true;
            let rosout = Rosout::start("robot1.tester", 4, move |log| {
                if std::mem::take(&mut first) {
                    let _ = gate_rx.recv();
                }
                let _ = out_tx.send(log);
            })
            .unwrap();
            tracing::warn!(step = 3, "first line");
            // Let the thread take the first line and block on the gate.
            std::thread::sleep(Duration::from_millis(100));
            let start = Instant::now();
            for i in 0..20 {
                tracing::info!("line {i}");
            }
            assert!(
                start.elapsed() < Duration::from_millis(500),
                "logging waited"
            );
            assert_eq!(rosout.dropped(), 16, "4 queued, 16 dropped");
            gate_tx.send(()).unwrap();
            drop(rosout);
            let got: Vec<Log> = out_rx.try_iter().collect();
            assert_eq!(got.len(), 5);
            assert_eq!(got[0].msg, "first line step=3");
            assert_eq!(got[0].level, Log::WARN);
            assert_eq!(got[0].name, "robot1.tester");
            assert!(got[0].file.ends_with("rosout.rs"), "{}", got[0].file);
            assert_eq!(got[0].function, module_path!());
            assert!(got[0].line > 0 && got[0].stamp.sec > 1_600_000_000);
            assert_eq!(got[1].msg, "line 0");
            assert_eq!(got[1].level, Log::INFO);
            // Once the node is gone its lines go nowhere.
            assert_eq!(ACTIVE.load(Ordering::Relaxed), 0);
        });
    }
}
