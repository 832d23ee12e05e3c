//! A node's background worker: jobs go in through a bounded queue and are done one at a
//! time, in order, on a thread of their own; results come back to the node's loop, which
//! polls them. Long work (generation, retargeting, refinement) never blocks message handling,
//! and a flood of requests is refused at the queue's limit instead of growing memory.

use std::sync::mpsc::{self, Receiver, SyncSender, TrySendError};
use std::thread::JoinHandle;

/// Why a job was not queued.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum SubmitError {
    /// `capacity` jobs are already waiting.
    #[error("the work queue is full ({0} jobs waiting, the node's max_queued); try again later")]
    Full(usize),
    /// The worker thread has ended (it panicked, or the node is shutting down).
    #[error("the worker has stopped")]
    Stopped,
}

/// A worker thread with a bounded job queue.
pub struct Worker<J, R> {
    jobs: Option<SyncSender<J>>,
    results: Receiver<R>,
    thread: Option<JoinHandle<()>>,
    capacity: usize,
}

impl<J: Send + 'static, R: Send + 'static> Worker<J, R> {
    /// Starts a thread named `name` that applies `work` to each job; at most `capacity` jobs
    /// wait besides the one being worked on.
    pub fn spawn(
        name: &str,
        capacity: usize,
        mut work: impl FnMut(J) -> R + Send + 'static,
    ) -> Result<Self, crate::RuntimeError> {
        // A rendezvous channel (capacity 0) would refuse every job the worker is not already
        // waiting for, so at least one job may wait.
        let (jobs, job_rx) = mpsc::sync_channel::<J>(capacity.max(1));
        let (done, results) = mpsc::channel::<R>();
        let thread = std::thread::Builder::new()
            .name(name.into())
            .spawn(move || {
                for job in job_rx {
                    if done.send(work(job)).is_err() {
                        break;
                    }
                }
            })
            .map_err(|e| crate::RuntimeError::Thread(name.into(), e.to_string()))?;
        Ok(Self {
            jobs: Some(jobs),
            results,
            thread: Some(thread),
            capacity: capacity.max(1),
        })
    }

    /// Queues a job without waiting; refused when the queue is full.
    pub fn submit(&self, job: J) -> Result<(), SubmitError> {
        let jobs = self.jobs.as_ref().ok_or(SubmitError::Stopped)?;
        jobs.try_send(job).map_err(|e| match e {
            TrySendError::Full(_) => SubmitError::Full(self.capacity),
            TrySendError::Disconnected(_) => SubmitError::Stopped,
        })
    }

    /// The results finished since the last call, oldest first.
    pub fn finished(&self) -> Vec<R> {
        self.results.try_iter().collect()
    }

    /// Lets the worker finish the queued jobs, waits for it and returns their results.
    pub fn finish(mut self) -> Vec<R> {
        self.jobs = None;
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
        self.results.try_iter().collect()
    }
}

impl<J, R> Drop for Worker<J, R> {
    fn drop(&mut self) {
        // Closing the queue ends the thread after its current job.
        self.jobs = None;
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::{Arc, Barrier};

    #[test]
    fn jobs_run_in_order_and_results_come_back() {
        let w = Worker::spawn("test", 4, |x: u32| x * 2).unwrap();
        for x in 0..4 {
            w.submit(x).unwrap();
        }
        assert_eq!(w.finish(), vec![0, 2, 4, 6]);
    }

    #[test]
    fn a_full_queue_refuses_and_keeps_what_it_has() {
        let gate = Arc::new(Barrier::new(2));
        let g = gate.clone();
        let w = Worker::spawn("test", 2, move |x: u32| {
            if x == 0 {
                g.wait();
            }
            x
        })
        .unwrap();
        w.submit(0).unwrap();
        // Job 0 is taken by the worker (which then waits on the gate) or still queued: either
        // way no more than one running plus two waiting fit.
        let mut accepted = 1;
        let mut refused = 0;
        for x in 1..10 {
            match w.submit(x) {
                Ok(()) => accepted += 1,
                Err(SubmitError::Full(2)) => refused += 1,
                Err(e) => panic!("unexpected {e}"),
            }
        }
        assert!((2..=3).contains(&accepted), "accepted {accepted}");
        assert_eq!(accepted + refused, 10);
        gate.wait();
        let done = w.finish();
        assert_eq!(done.len(), accepted);
        assert_eq!(done[0], 0);
        assert!(done.windows(2).all(|p| p[0] < p[1]), "in order: {done:?}");
        assert!(
            SubmitError::Full(2).to_string().contains("max_queued"),
            "the refusal names the parameter"
        );
    }
}
