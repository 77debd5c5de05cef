//! Shared helpers of the integration tests: private network namespaces for tests that open
//! DDS participants ([`netns`]), a rig node in a thread and reading recordings back
//! ([`rig`]), the test binary re-executed as `robofly` ([`role`]), and the Python helpers of
//! the ROS 2 tests ([`ros2`]), and a `metadata.yaml` decoder with rosbag2's own field rules
//! ([`rosbag2`]).

pub mod netns;
pub mod rig;
pub mod role;
pub mod ros2;
pub mod rosbag2;

use std::path::{Path, PathBuf};

/// The repository root.
pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}
