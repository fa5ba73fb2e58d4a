//! The `ember` command line (clap): one file per subcommand.
//!
//! `main.rs` only parses, calls [`run`], prints errors and sets the exit
//! code; everything else is library code.

pub mod bench;
mod compare;
mod converge;
mod render;

use clap::{Parser, Subcommand};

pub use bench::BenchArgs;
pub use compare::{CompareArgs, DISAGREE_EXIT_CODE};
pub use converge::ConvergeArgs;
pub use render::RenderArgs;

/// ember: a physically based Monte Carlo renderer.
#[derive(Debug, Parser)]
#[command(name = "ember", version, about, long_about = None)]
pub struct Cli {
    /// The subcommand.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Render a scene (.toml) or a model (.obj) to EXR and PNG.
    Render(Box<RenderArgs>),
    /// Time BVH builds and rays/s of Embree and the built-in BVH on the
    /// same rays (docs/benchmarks.md).
    Bench(BenchArgs),
    /// Measure error against a reference for combinations of settings ×
    /// spp or time budgets: CSV, JSON, a table and log–log plots.
    Converge(ConvergeArgs),
    /// Render a scene with two sets of settings and test that the images
    /// agree up to noise (exit code 3 if not).
    Compare(CompareArgs),
}

/// Runs the parsed command line; returns the process exit code.
pub fn run(cli: Cli) -> Result<i32, crate::Error> {
    match cli.command {
        Command::Render(args) => render::execute(*args),
        Command::Bench(args) => bench::run(&args).map(|()| 0),
        Command::Converge(args) => converge::execute(args),
        Command::Compare(args) => compare::execute(args),
    }
}
