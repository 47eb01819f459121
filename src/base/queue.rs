//! Which queues exist and which a pass asks for: the device-free picture of
//! a device that plans are compiled against.

/// Which queue a pass wants.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum QueueClass {
    /// The graphics queue (lane 0).
    Graphics,
    /// The async-compute queue, when the device and lane mode provide one.
    AsyncCompute,
}

/// The queues a plan may use; a device-free picture of a `Gpu`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct QueueSetup {
    /// Graphics queue family.
    pub graphics_family: u32,
    /// Family of a compute queue distinct from the graphics queue, if any.
    pub compute_family: Option<u32>,
}
