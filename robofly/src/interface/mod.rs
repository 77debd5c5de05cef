//! The rig interface: ROS 2 message types ([`wire`]), topic and service names with their QoS
//! ([`topics`]), the joint-space types both ends share ([`joint`]) and the transports that
//! move messages ([`transport`]: ROS 2, iceoryx2, in-memory), and the DDS Security of the
//! ROS 2 transport ([`security`]: keystores, governance and permissions).

pub mod joint;
pub mod security;
pub mod topics;
pub mod transport;
pub mod wire;
