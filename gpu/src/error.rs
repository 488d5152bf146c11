//! What can go wrong on the GPU side, each with a message that says what to do.

#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    #[error(
        "no GPU adapter found ({0}). Install a Vulkan driver; without a GPU, Mesa's software \
         driver works: `apt-get install mesa-vulkan-drivers libvulkan1`. To skip the GPU tests \
         on purpose, set CONETRACE_SKIP_GPU_TESTS=1"
    )]
    NoAdapter(String),
    #[error("the adapter `{adapter}` refused a device: {message}")]
    Device { adapter: String, message: String },
    #[error(
        "the {what} needs {bytes} bytes, over the adapter's `{limit}` of {max} bytes \
         (lower the voxel resolution or the image size)"
    )]
    BufferTooLarge {
        what: String,
        bytes: u64,
        limit: &'static str,
        max: u64,
    },
    #[error("the adapter's `{limit}` is {have}, but conetrace needs {need}")]
    Limit {
        limit: &'static str,
        have: u64,
        need: u64,
    },
    #[error("{what} needs {groups} workgroups, over the adapter's limit of {max}×{max}")]
    TooManyWorkgroups {
        what: &'static str,
        groups: u64,
        max: u32,
    },
    #[error("{what} needs {total} jobs (rows of triangles), over the 2^32 a job index can count")]
    TooManyJobs { what: &'static str, total: u64 },
    #[error(
        "voxelization marked {count} fragments, more than the {capacity} the GPU's fragment \
         list has room for: a bug in `bounds::fragment_bound`, please report it with the scene"
    )]
    FragmentListOverflow { count: u64, capacity: u64 },
    #[error(
        "two GPU frames are already pending: finish one (`GpuRenderer::finish`) before \
         submitting another"
    )]
    FramesInFlight,
    #[error("the {stage} stage's WGSL binds `{name}`, a buffer the renderer does not make")]
    Binding { stage: &'static str, name: String },
    #[error("wgpu reported an error during {during}: {message}")]
    Wgpu { during: String, message: String },
}
