//! Errors of the renderer and the video writers.

use std::path::PathBuf;

/// Everything that can go wrong while rendering or encoding.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RenderError {
    /// No wgpu adapter could be created.
    #[error(
        "no graphics adapter found; tried: {tried}.\n\
         armsim renders on the CPU through Mesa when there is no GPU: install Mesa's drivers \
         (Debian/Ubuntu: `apt-get install libegl1 libgl1-mesa-dri` for the GL backend, and \
         `mesa-vulkan-drivers` for Vulkan's lavapipe), or pick a backend with \
         WGPU_BACKEND=gl|vulkan"
    )]
    NoAdapter {
        /// What was asked for and what each attempt answered.
        tried: String,
    },
    /// The adapter refused a device.
    #[error("the adapter `{adapter}` refused a device: {message}")]
    Device {
        /// Adapter name.
        adapter: String,
        /// wgpu's message.
        message: String,
    },
    /// A GPU operation failed (validation, out of memory, lost device).
    #[error("GPU error: {0}")]
    Gpu(String),
    /// An invalid option (size, fps, camera), caught before any work.
    #[error("{field}: {message}")]
    Invalid {
        /// The option, as the user wrote it (`--size`, `camera.fov`).
        field: String,
        /// What was wrong and what is expected.
        message: String,
    },
    /// A mesh file could not be read.
    #[error("mesh {}: {message}", path.display())]
    Mesh {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// A mesh that the URDF names was not found.
    #[error("link `{link}`: mesh `{uri}` not found (give its package with --package-path NAME=DIR or ROS_PACKAGE_PATH)")]
    MissingMesh {
        /// The link.
        link: String,
        /// The URI as written.
        uri: String,
    },
    /// A recorded run could not be read.
    #[error("{}: {message}", path.display())]
    Recording {
        /// The file.
        path: PathBuf,
        /// What went wrong, with the line where it applies.
        message: String,
    },
    /// The encoder failed.
    #[error("video encoder: {0}")]
    Encode(String),
    /// A file could not be written or read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// Stopped on request (Ctrl-C); nothing partial was left under the final name.
    #[error("interrupted after {frames} of {total} frames; no partial video was kept")]
    Interrupted {
        /// Frames finished.
        frames: usize,
        /// Frames asked.
        total: usize,
    },
}

impl RenderError {
    pub(crate) fn invalid(field: &str, message: impl Into<String>) -> Self {
        RenderError::Invalid {
            field: field.to_string(),
            message: message.into(),
        }
    }

    pub(crate) fn io(path: &std::path::Path, source: std::io::Error) -> Self {
        RenderError::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}
