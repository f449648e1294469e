//! One module per subcommand; each exposes `Args` and `run(Args) -> anyhow::Result<i32>`.

pub mod arena;
pub mod detect;
pub mod markers;
pub mod render;
