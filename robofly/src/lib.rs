//! The robofly application: command line, rig interface, rig node, controller, sweeps,
//! recording and analysis.
//!
//! Layers inside the crate (each a module folder; arrows point at what a module uses):
//! `commands` → `sweep` → (`controller`, `rig`, `record`, `report` → `analysis`) → `interface`
//! (wire types, topics, joint types, transports).
#![warn(missing_docs)]

/// A progress line on stderr that never fails the run: a closed or full stderr (a pipe into
/// `head`, a vanished terminal) loses the line, nothing else.
macro_rules! progress {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($arg)*);
    }};
}

pub mod analysis;
pub mod cli;
pub mod commands;
pub mod controller;
pub mod interface;
pub mod logging;
pub mod netns;
pub mod record;
pub mod report;
pub mod rig;
pub mod sweep;
pub mod wingbeat_io;

pub use interface::{security, topics, transport, wire};
