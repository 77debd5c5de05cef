//! [`RigBackend`] over the `sim_rig` simulator: joint setpoints go through the rig's motor
//! map (stepper index, servo pulse) into `sim_rig::rig::Rig::step`; the measurements are the
//! simulated encoders (actual joint states), the simulated F/T transducer and the actuator
//! flags.

use super::{JointSetpoint, RigBackend, RigSample};
use crate::wire::sample_flags as flags;
use kinematics::wingbeat::{Angle, PerAngle, PerWing, Wing};
use sim_rig::config::RigConfig;
use sim_rig::motor_map::Commands;
use sim_rig::rig::{Rig, RigError};

/// Samples averaged by a tare request.
pub const TARE_SAMPLES: usize = 100;

/// The simulated rig as a backend of the rig node.
#[derive(Debug, Clone)]
pub struct SimRigBackend {
    cfg: RigConfig,
    rig: Rig,
    last_cmd: Commands,
    last: RigSample,
    /// Setpoints the motor map refused (beyond a mechanical limit); the previous command was
    /// held for them.
    pub refused_setpoints: u64,
    /// Steps in which `Rig::step` failed; the previous sample was reported for them.
    pub step_errors: u64,
}

impl SimRigBackend {
    /// Build the simulated rig from `cfg` with sensor noise seed `seed`.
    pub fn new(cfg: RigConfig, seed: u64) -> Result<Self, RigError> {
        Ok(SimRigBackend {
            rig: Rig::new(cfg.clone(), seed)?,
            cfg,
            last_cmd: Commands::default(),
            last: RigSample::default(),
            refused_setpoints: 0,
            step_errors: 0,
        })
    }

    /// The simulator.
    pub fn rig(&self) -> &Rig {
        &self.rig
    }
}

fn angles(sp: &JointSetpoint) -> PerWing<PerAngle<f64>> {
    PerWing::from_fn(|w| {
        let o = match w {
            Wing::Left => 0,
            Wing::Right => 3,
        };
        PerAngle::from_fn(|a| {
            sp.position[o + match a {
                Angle::Stroke => 0,
                Angle::Deviation => 1,
                Angle::Rotation => 2,
            }]
        })
    })
}

impl SimRigBackend {
    /// [`RigBackend::step`], also returning the simulator's truth loads of the step (each
    /// term, sensor frame) — what the hardware cannot report; `None` if the step failed.
    pub fn step_with_truth(
        &mut self,
        sp: &JointSetpoint,
        dt_s: f64,
    ) -> (RigSample, Option<sim_rig::rig::TruthLoads>) {
        let cmd = match self.rig.motor_map().commands(&angles(sp)) {
            Ok(c) => c,
            Err(_) => {
                self.refused_setpoints += 1;
                self.last_cmd
            }
        };
        self.last_cmd = cmd;
        let m = match self.rig.step(&cmd, dt_s) {
            Ok(m) => m,
            Err(_) => {
                self.step_errors += 1;
                let held = RigSample {
                    saturated: true,
                    flags: flags::HELD,
                    ..self.last
                };
                return (held, None);
            }
        };
        let mut s = self.last;
        s.flags = 0;
        for (wi, w) in [Wing::Left, Wing::Right].into_iter().enumerate() {
            let st = m.actual.get(w);
            for (ai, a) in Angle::ALL.into_iter().enumerate() {
                s.position[wi * 3 + ai] = st.get(a)[0];
                s.velocity[wi * 3 + ai] = st.get(a)[1];
            }
            let f = m.flags.get(w);
            s.lost_steps[wi] = *m.lost_steps.get(w);
            if f.stroke.over_rate
                || f.deviation.pulse_limited
                || f.deviation.slew_limited
                || f.rotation.pulse_limited
                || f.rotation.slew_limited
                || f.command_beyond_limit
            {
                s.flags |= flags::ACTUATOR_LIMITED;
            }
        }
        match &m.sensor {
            Some(ss) => {
                s.force = [ss.wrench[0], ss.wrench[1], ss.wrench[2]];
                s.torque = [ss.wrench[3], ss.wrench[4], ss.wrench[5]];
                if ss.saturated.iter().any(|b| *b) || ss.over_range.iter().any(|b| *b) {
                    s.flags |= flags::SENSOR_SATURATED;
                }
            }
            // No transducer sample in this step: the previous one is repeated.
            None => s.flags |= flags::HELD,
        }
        s.saturated = s.flags & (flags::SENSOR_SATURATED | flags::ACTUATOR_LIMITED) != 0;
        self.last = s;
        (s, Some(m.truth))
    }
}

impl RigBackend for SimRigBackend {
    fn step(&mut self, sp: &JointSetpoint, dt_s: f64) -> RigSample {
        self.step_with_truth(sp, dt_s).0
    }

    fn reset(&mut self, seed: u64, t0_ns: i64) -> bool {
        // The configuration was accepted by `new`, so building it again cannot fail; if it
        // did, the rig would keep its state and say so.
        match Rig::new(self.cfg.clone(), seed) {
            Ok(mut rig) => {
                // The transducer's slow drift is a function of absolute rig time: it goes on
                // across the restart (sim_rig::sensor::ForceTorqueSensor::set_time_origin_s).
                if rig
                    .sensor_mut()
                    .set_time_origin_s(t0_ns as f64 * 1e-9)
                    .is_err()
                {
                    return false;
                }
                self.rig = rig;
                self.last_cmd = Commands::default();
                self.last = RigSample::default();
                true
            }
            Err(_) => false,
        }
    }

    fn tare(&mut self) {
        // A tare of TARE_SAMPLES samples; only fails for a zero count.
        let _ = self.rig.sensor_mut().start_tare(TARE_SAMPLES);
    }
}
