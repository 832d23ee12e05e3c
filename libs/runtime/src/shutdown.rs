//! Clean shutdown on SIGINT and SIGTERM: the first signal asks the program to finish what it
//! is doing (close files, stop nodes); a second one terminates it at once.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// A flag that turns true when the process is asked to stop.
#[derive(Clone)]
pub struct Shutdown {
    requested: Arc<AtomicBool>,
}

impl Shutdown {
    /// Installs the handlers for SIGINT and SIGTERM.
    pub fn install() -> std::io::Result<Shutdown> {
        let requested = Arc::new(AtomicBool::new(false));
        for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
            // Order matters: the conditional default acts on the second signal only.
            signal_hook::flag::register_conditional_shutdown(signal, 130, Arc::clone(&requested))?;
            signal_hook::flag::register(signal, Arc::clone(&requested))?;
        }
        Ok(Shutdown { requested })
    }

    /// A flag that only [`Shutdown::request`] sets (for tests and embedded use).
    pub fn manual() -> Shutdown {
        Shutdown {
            requested: Arc::new(AtomicBool::new(false)),
        }
    }

    /// Whether a stop was asked for.
    pub fn is_requested(&self) -> bool {
        self.requested.load(Ordering::SeqCst)
    }

    /// Asks for a stop from inside the program.
    pub fn request(&self) {
        self.requested.store(true, Ordering::SeqCst);
    }

    /// Sleeps for `d` unless a stop comes first; returns false if it did.
    pub fn sleep(&self, d: Duration) -> bool {
        let end = Instant::now() + d;
        while !self.is_requested() {
            let now = Instant::now();
            if now >= end {
                return true;
            }
            std::thread::sleep((end - now).min(Duration::from_millis(20)));
        }
        false
    }
}
