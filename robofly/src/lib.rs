//! The robofly application: command line, controller, transports, recording and analysis.
#![warn(missing_docs)]

pub mod analysis;
pub mod cli;
pub mod commands;
pub mod controller;
pub mod netns;
pub mod record;
pub mod rig_node;
pub mod sim_backend;
pub mod sweep;
pub mod topics;
pub mod transport;
pub mod wingbeat_io;
pub mod wire;
