//! Errors of the demo's own stages (the others report their own).

/// What went wrong while filming or checking.
#[derive(Debug, thiserror::Error)]
pub enum DemoError {
    /// The renderer refused a scene or failed on a frame.
    #[error("rendering {what}: {source}")]
    Render {
        /// Which video.
        what: String,
        /// Why.
        source: tagtrail_render::RenderError,
    },
    /// The video could not be written.
    #[error("writing {path}: {source}")]
    Video {
        /// The file.
        path: String,
        /// Why.
        source: tagtrail_video::VideoError,
    },
    /// The designed run could not be laid on the track.
    #[error("designing run `{run}`: {message}")]
    Design {
        /// Which run.
        run: &'static str,
        /// Why.
        message: String,
    },
}
