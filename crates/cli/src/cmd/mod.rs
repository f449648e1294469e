//! One module per subcommand; each exposes `Args` and `run(Args) -> anyhow::Result<i32>`.

pub mod arena;
pub mod calibrate;
pub mod demo;
pub mod detect;
pub mod dock;
pub mod evaluate;
pub mod ideal;
pub mod localize;
pub mod markers;
pub mod rank;
pub mod render;
pub mod track;
