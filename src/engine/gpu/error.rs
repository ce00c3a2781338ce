//! Why the GPU engine could not do its work.

/// Why the GPU engine could not do its work.
#[derive(Debug, Clone, thiserror::Error)]
pub enum GpuError {
    #[error("no GPU adapter found{0}")]
    NoAdapter(String),
    #[error("the GPU ran out of memory: {0}")]
    OutOfMemory(String),
    #[error("the GPU device was lost: {0}")]
    DeviceLost(String),
    #[error("GPU error: {0}")]
    Other(String),
    /// The caller asked the batch to stop (between dispatches).
    #[error("stopped before the batch finished")]
    Stopped,
}
