//! What a frame reports, and the caller's semaphores it waits on and signals.

use crate::base::QueueClass;
use ash::vk;

/// A semaphore the frame waits on before its first submission.
#[derive(Debug, Clone, Copy)]
pub struct ExternalWait {
    /// Binary or timeline semaphore.
    pub semaphore: vk::Semaphore,
    /// Timeline value (ignored for binary semaphores).
    pub value: u64,
    /// Stages that wait.
    pub stage: vk::PipelineStageFlags2,
}

/// A semaphore the frame signals after its last submission.
#[derive(Debug, Clone, Copy)]
pub struct ExternalSignal {
    /// Binary or timeline semaphore.
    pub semaphore: vk::Semaphore,
    /// Timeline value (ignored for binary semaphores).
    pub value: u64,
    /// Stages whose completion is signalled.
    pub stage: vk::PipelineStageFlags2,
}

/// GPU time of one pass.
#[derive(Debug, Clone, PartialEq)]
pub struct PassTiming {
    /// Pass name.
    pub name: String,
    /// Queue class it asked for.
    pub queue: QueueClass,
    /// Lane it ran on.
    pub lane: usize,
    /// Milliseconds between its begin and end timestamps (`None` when the
    /// queue has no timestamps).
    pub gpu_ms: Option<f64>,
}

/// What one frame cost.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FrameStats {
    /// Frame number (0-based, per executor).
    pub frame: u64,
    /// Per-pass GPU times in plan order.
    pub passes: Vec<PassTiming>,
    /// Bytes of device memory bound to the frame's transients.
    pub transient_bytes: u64,
    /// Number of queue submissions.
    pub submissions: usize,
    /// What each submission waited on and signalled, in submission order.
    pub submitted: Vec<SubmissionSync>,
}

/// The timeline semaphores of one queue submission, as it was submitted:
/// each lane has one timeline, and a submission signals its lane's next
/// value. What a single queue happens to serialise anyway shows here too.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct SubmissionSync {
    /// Lane it ran on.
    pub lane: usize,
    /// (lane, value) of every timeline it waited for: the submissions of
    /// this frame it depends on and, for a frame's first, the last
    /// submission of the frame before.
    pub waits: Vec<(usize, u64)>,
    /// The value of its lane's timeline it signalled.
    pub signal: u64,
    /// How many of the caller's semaphores it waited on (the frame's first).
    pub external_waits: usize,
    /// How many of the caller's semaphores it signalled (the frame's last).
    pub external_signals: usize,
}

impl FrameStats {
    /// Sum of pass times (missing timestamps count as zero).
    pub fn total_gpu_ms(&self) -> f64 {
        self.passes.iter().filter_map(|p| p.gpu_ms).sum()
    }
    /// Time of the pass called `name`.
    pub fn pass_ms(&self, name: &str) -> Option<f64> {
        self.passes
            .iter()
            .find(|p| p.name == name)
            .and_then(|p| p.gpu_ms)
    }
}
