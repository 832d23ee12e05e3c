//! A node's time source, as ROS 2 defines it: wall time, or with the standard parameter
//! `use_sim_time` the newest time on `/clock` (zero until the first one arrives). Message
//! stamps come from here.

use std::sync::{Arc, Mutex};

use msgs::builtin_interfaces::Time;
use msgs::rosgraph_msgs;
use ros2_client::Subscription;

/// Wall time or simulated time; cheap to clone and to send to worker threads.
#[derive(Clone)]
pub struct Clock {
    sim: Option<Arc<SimTime>>,
}

struct SimTime {
    clock: Mutex<Subscription<rosgraph_msgs::Clock>>,
    latest: Mutex<Time>,
}

impl Clock {
    /// Wall time.
    pub fn wall() -> Clock {
        Clock { sim: None }
    }

    /// Simulated time from a `/clock` subscription.
    pub fn simulated(clock: Subscription<rosgraph_msgs::Clock>) -> Clock {
        Clock {
            sim: Some(Arc::new(SimTime {
                clock: Mutex::new(clock),
                latest: Mutex::new(Time::default()),
            })),
        }
    }

    /// Whether this is simulated time.
    pub fn is_simulated(&self) -> bool {
        self.sim.is_some()
    }

    /// The current time: wall time, or the newest `/clock` (it never goes back).
    pub fn now(&self) -> Time {
        let Some(sim) = &self.sim else {
            return Time::now();
        };
        let mut latest = sim.latest.lock().unwrap_or_else(|e| e.into_inner());
        if let Ok(sub) = sim.clock.lock() {
            while let Ok(Some((m, _))) = sub.take() {
                *latest = (*latest).max(m.clock);
            }
        }
        *latest
    }

    /// A header stamped now.
    pub fn header(&self, frame_id: &str) -> msgs::std_msgs::Header {
        msgs::std_msgs::Header {
            stamp: self.now(),
            frame_id: frame_id.to_string(),
        }
    }
}

impl std::fmt::Debug for Clock {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(if self.is_simulated() {
            "Clock(simulated)"
        } else {
            "Clock(wall)"
        })
    }
}
