//! The `cushion` desktop host as a library: scene files, the runner and its outputs. The
//! `cushion` binary is a thin command line over it; tests (and other programs) use it directly.
//! It holds no physics of its own: everything maps onto the kernel and the boundary plugins.

pub mod bench;
pub mod build;
pub mod builtin;
pub mod compare;
pub mod enclosure;
pub mod memory;
pub mod output;
pub mod plot;
pub mod probes;
pub mod run;
pub mod scene;
pub mod study;
pub mod sweep;
pub mod vtk;

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

/// Set by Ctrl-C, SIGTERM or SIGHUP: the run stops after the current step.
pub static STOP: AtomicBool = AtomicBool::new(false);

/// A failure the user should read: what went wrong, and the exit code it maps to.
#[derive(Debug)]
pub struct Failure {
    /// What went wrong, for the user.
    pub message: String,
    /// The process exit code it maps to.
    pub code: u8,
}

impl Failure {
    /// Bad input (arguments, files): exit code 2.
    pub fn input(message: impl Into<String>) -> Self {
        Self {
            message: message.into(),
            code: 2,
        }
    }

    /// A failure while running (I/O, solver): exit code 1.
    pub fn run(message: impl Into<String>) -> Self {
        Self {
            message: message.into(),
            code: 1,
        }
    }
}

/// Default output folder for a command.
pub fn default_out(name: &str) -> PathBuf {
    PathBuf::from("out").join(name)
}
