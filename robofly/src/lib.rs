//! The robofly application: command line, controller, transports, recording and analysis.
#![warn(missing_docs)]
