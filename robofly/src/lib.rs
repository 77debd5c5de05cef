//! The robofly application: command line, controller, transports, recording and analysis.
#![warn(missing_docs)]

pub mod controller;
pub mod netns;
pub mod record;
pub mod rig_node;
pub mod topics;
pub mod transport;
pub mod wire;
pub mod sim_backend;
