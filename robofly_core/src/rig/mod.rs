//! The rig side of the interface: the node that executes setpoints and publishes loads
//! ([`node`]), its look-ahead buffer ([`buffer`]), and the backends behind it — the simulated
//! RoboFly ([`sim_backend`]) and an ideal tracking backend for interface tests.

// Joint loops index several per-joint arrays at once; indices read clearer than zips.
#![allow(clippy::needless_range_loop)]

pub mod buffer;
pub mod node;
pub mod ros2_control;
pub mod sim_backend;

pub use node::{ClockMode, RigError, RigNode, RigNodeConfig, RigReport, run_rig, run_rig_sim};
pub use robofly_io::joint::{JOINTS, JointSetpoint};

/// One rig step's measurements.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RigSample {
    /// Measured joint angles (rad).
    pub position: [f64; JOINTS],
    /// Measured joint rates (rad/s).
    pub velocity: [f64; JOINTS],
    /// Force in the sensor frame (N), after tare.
    pub force: [f64; 3],
    /// Torque in the sensor frame (N·m), after tare.
    pub torque: [f64; 3],
    /// Steps lost by each stroke stepper so far (left, right).
    pub lost_steps: [i64; 2],
    /// Whether any actuator or the sensor saturated in this step.
    pub saturated: bool,
    /// Quality of this sample: [`robofly_io::wire::sample_flags`] bits (sensor saturated or over
    /// range, actuator limited, sample held).
    pub flags: u8,
    /// The joint setpoint the rig executed in this step (rad), filled in by the node.
    pub commanded: [f64; JOINTS],
    /// The transducer's six ADC codes of this sample, given only when they reproduce `force`
    /// and `torque` bit for bit through [`RigBackend::gauge_calibration`] and `gauge_tare_v`
    /// ([`robofly_io::wire::gauge_wrench`]); `None` otherwise (no ADC, a held sample, the sample
    /// in which a tare completes).
    pub gauge_code: Option<[i32; 6]>,
    /// The tare in force for `gauge_code` (gauge volts).
    pub gauge_tare_v: [f64; 6],
}

impl RigSample {
    /// Force and torque as `[Fx, Fy, Fz, Tx, Ty, Tz]` (sensor frame, N, N·m).
    pub fn wrench(&self) -> [f64; 6] {
        let (f, q) = (self.force, self.torque);
        [f[0], f[1], f[2], q[0], q[1], q[2]]
    }
}

/// The physics of the rig: the simulator or the hardware driver.
pub trait RigBackend: Send {
    /// Advance by `dt_s` (s) following `setpoint` and return the measurements at the end.
    fn step(&mut self, setpoint: &JointSetpoint, dt_s: f64) -> RigSample;
    /// Zero the F/T sensor at the current load.
    fn tare(&mut self);
    /// The transducer's gauge calibration when its samples come from ADC codes: volts per
    /// code and the calibration matrix `C` (36 values row-major). Samples may then carry
    /// [`RigSample::gauge_code`], and the rig publishes the compact gauge form of
    /// `WrenchBatch`. Default: none.
    fn gauge_calibration(&self) -> Option<(f64, [f64; 36])> {
        None
    }
    /// Start over from a fresh state whose random streams are seeded by `seed`, at rest in
    /// the park pose (a lock-step simulation's segment start), with the fresh state at rig
    /// time `t0_ns` (ns): what is a function of absolute time (a transducer's temperature
    /// drift) continues from there. Hardware cannot; it returns `false` and keeps its state.
    fn reset(&mut self, seed: u64, t0_ns: i64) -> bool {
        let _ = (seed, t0_ns);
        false
    }
}

/// A backend whose joints follow the setpoint exactly and whose sensor measures the inertial
/// reaction of the wing drives (`I · q̈` about each joint axis, projected on the sensor
/// axes). It is for transport and interface tests, not a fluid model: the loads of wings in
/// oil come from `sim_rig`.
#[derive(Debug, Clone)]
pub struct TrackingBackend {
    /// Drive inertia about each joint axis (kg·m²).
    pub inertia: [f64; JOINTS],
    offset_force: [f64; 3],
    offset_torque: [f64; 3],
    last: RigSample,
}

impl Default for TrackingBackend {
    fn default() -> Self {
        TrackingBackend {
            inertia: [2e-3, 1e-3, 5e-4, 2e-3, 1e-3, 5e-4],
            offset_force: [0.0; 3],
            offset_torque: [0.0; 3],
            last: RigSample::default(),
        }
    }
}

impl RigBackend for TrackingBackend {
    fn step(&mut self, sp: &JointSetpoint, _dt_s: f64) -> RigSample {
        let i = &self.inertia;
        let a = &sp.acceleration;
        // Stroke about z, deviation about x, rotation about y of each wing; the right wing's
        // axes are mirrored in y.
        let torque = [
            -(i[1] * a[1] + i[4] * a[4]) - self.offset_torque[0],
            -(i[2] * a[2] - i[5] * a[5]) - self.offset_torque[1],
            -(i[0] * a[0] - i[3] * a[3]) - self.offset_torque[2],
        ];
        // Force from the wing-root lever arm (0.05 m) of the stroke reaction.
        let force = [
            0.0 - self.offset_force[0],
            (i[0] * a[0] + i[3] * a[3]) / 0.05 - self.offset_force[1],
            0.0 - self.offset_force[2],
        ];
        self.last = RigSample {
            position: sp.position,
            velocity: sp.velocity,
            force,
            torque,
            lost_steps: [0, 0],
            saturated: false,
            flags: 0,
            commanded: sp.position,
            ..Default::default()
        };
        self.last
    }
    fn tare(&mut self) {
        for k in 0..3 {
            self.offset_force[k] += self.last.force[k];
            self.offset_torque[k] += self.last.torque[k];
        }
    }
    fn reset(&mut self, _seed: u64, _t0_ns: i64) -> bool {
        let inertia = self.inertia;
        *self = TrackingBackend {
            inertia,
            ..TrackingBackend::default()
        };
        true
    }
}
