//! What the plan checker reports: each violation with its kind.

/// What kind of violation a [`Finding`] is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum FindingKind {
    /// The graph has declaration errors, so no plan is modelled.
    Declaration,
    /// The plan does not fit the graph: another graph's plan, passes
    /// missing or on the wrong lane, waits on later submissions.
    Structure,
    /// An access or transition is not ordered after (or not made visible
    /// to) an earlier conflicting one: a data race.
    Hazard,
    /// A subresource is in the wrong layout for a use or an export.
    Layout,
    /// Queue-family ownership is wrong: used while another family owns it,
    /// released and never acquired, transferred while shared.
    Ownership,
    /// Contents are read that nothing wrote, or discarded while defined.
    Contents,
    /// A barrier or wait names stages the queue's family does not support.
    UnsupportedStage,
    /// A barrier names a missing resource, subresource or the wrong kind.
    Barrier,
    /// Two transients that share memory are alive at once, or one takes
    /// the memory over before the other's uses are done.
    Aliasing,
}

/// One violation [`check_plan`](super::check_plan) found.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Finding {
    /// Its kind, for callers that act on it.
    pub kind: FindingKind,
    /// What is wrong, naming the pass, resource and submission.
    pub message: String,
}

impl Finding {
    pub(super) fn new(kind: FindingKind, message: String) -> Self {
        Self { kind, message }
    }
}

impl std::fmt::Display for Finding {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:?}: {}", self.kind, self.message)
    }
}
