//! The `tagtrail` binary: parses arguments, calls one function per subcommand, prints the
//! error chain once and exits with a documented code.
//!
//! Exit codes: 0 success, 1 the command ran but some inputs failed (reported), 2 error.

use clap::{Parser, Subcommand};

mod cmd;

/// tagtrail: see robots through ArUco markers.
#[derive(Parser)]
#[command(name = "tagtrail", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Marker dictionaries and printable markers, sheets, boards and arenas.
    Markers(cmd::markers::Args),
    /// Built-in arenas and layout files.
    Arena(cmd::arena::Args),
    /// Detect markers in images.
    Detect(cmd::detect::Args),
    /// Render synthetic images and sequences with exact ground truth.
    Render(cmd::render::Args),
    /// Calibrate a camera from a chessboard, ChArUco board, marker board or the arena.
    Calibrate(cmd::calibrate::Args),
    /// Marker-guided docking: simulate the methods in the rendered closed loop.
    Dock(cmd::dock::Args),
    /// Judge line-follower runs (trace files) against an ideal path: metrics, ranking, report.
    Evaluate(cmd::evaluate::Args),
    /// Judge and rank many runs into a report directory (page, metrics, plots).
    Rank(cmd::rank::Args),
    /// The ideal path: extract it from an image of the arena, or check an ideal file.
    Ideal(cmd::ideal::Args),
    /// Video of the arena to the robot's trace (camera pose per frame, robot on its plane).
    Localize(cmd::localize::Args),
    /// One shot: calibrate from the video's arena markers when no camera is given, then localize.
    Track(cmd::track::Args),
    /// A whole competition judged end to end on the built-in example, checked against the truth.
    Demo(cmd::demo::Args),
}

fn main() {
    // A closed pipe (`tagtrail ... | head`) ends the program quietly, as other Unix tools do,
    // instead of panicking inside println!.
    #[cfg(unix)]
    // SAFETY: restoring the default disposition of SIGPIPE before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Markers(a) => cmd::markers::run(a),
        Command::Arena(a) => cmd::arena::run(a),
        Command::Detect(a) => cmd::detect::run(a),
        Command::Render(a) => cmd::render::run(a),
        Command::Calibrate(a) => cmd::calibrate::run(a),
        Command::Dock(a) => cmd::dock::run(a),
        Command::Evaluate(a) => cmd::evaluate::run(a),
        Command::Rank(a) => cmd::rank::run(a),
        Command::Ideal(a) => cmd::ideal::run(a),
        Command::Localize(a) => cmd::localize::run(a),
        Command::Track(a) => cmd::track::run(a),
        Command::Demo(a) => cmd::demo::run(a),
    };
    match result {
        Ok(code) => std::process::exit(code),
        Err(e) => {
            eprintln!("tagtrail: error: {e}");
            for cause in e.chain().skip(1) {
                eprintln!("  caused by: {cause}");
            }
            std::process::exit(2);
        }
    }
}
