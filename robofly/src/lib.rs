//! The robofly application: command line, controller, transports, recording and analysis.
#![warn(missing_docs)]

pub mod cli;
pub mod commands;
pub mod wingbeat_io;
pub mod analysis;
pub mod sweep;
pub mod netns;
pub mod record;
pub mod transport;
pub mod wire;
pub mod controller;
pub mod rig_node;
pub mod topics;
pub mod sim_backend;
